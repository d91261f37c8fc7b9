"""State estimation from sensors only: measured CoM, CoM velocity and ZMP for the observers of both planes.

Per control tick, from one :class:`walker.interfaces.SensorRecord`:

1. the support foot, from the FSR load share with hysteresis (:mod:`walker.estimation.support`);
2. the torso orientation, the IMU's orientation complemented by its gyro (:mod:`walker.estimation.orientation`);
3. the floating base from encoders, that orientation and the support sole's world position, then the CoM
   (:mod:`walker.estimation.base`);
4. the ZMP from the FSRs at their world positions (:mod:`walker.estimation.zmp`);
5. the CoM velocity by a filtered finite difference (:mod:`walker.estimation.velocity`).

Where the support sole is. Each sole has an *anchor*, its world position while it supports. At start the
anchors are the standing feet. When the support passes to the other foot, that foot's anchor is taken where
the kinematics (still referenced to the old support foot, at the same tick) puts it, with z set to the ground
height (flat ground): the estimate is then continuous across the switch, and the anchors follow where the feet
really landed, not where they were planned. A caller that prefers the plan can pass the sole position
explicitly (``update(record, p_world_support=...)``) or call :meth:`StateEstimator.set_anchor`.

Leg odometry (``Estimate.com_odometry``, the world-frame CoM whatever anchors the caller imposes) chains the
soles the same way, but it takes the new support sole's offset from the old one as the *mean over the double
support* before the switch (every tick since each foot carries ``odometry_min_share`` of the load and at least
``min_contact_force``), not the offset of the switching tick alone: both feet stand still then, so each tick
measures the same offset with fresh IMU noise and encoder quantisation, and the mean of n ticks has 1/sqrt(n) of
their error. A single tick's error adds up over the steps of a walk like a random walk. The share keeps out the
first ticks after a touch-down, when the landing foot, lightly loaded, can still slide into place (averaging
from the first newton on biases every step the same way; docs/walking.md).

The observers get y = (c, p) per plane: :meth:`Estimate.plane` (``"x"`` sagittal, ``"y"`` lateral). With
no load on the feet there is no ZMP and the measurement is ``None``: the observer then predicts only.

Contact decisions are the estimator's alone: the support foot of the floating base (the tracker's hysteresis on the
load share) and which feet carry at least ``touchdown_force`` (:attr:`Estimate.loaded`, what a walker reads as a
swing foot's touch-down).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from walker.errors import ConfigError, check_choice, check_finite, check_range
from walker.estimation.base import BaseEstimate, FloatingBaseEstimator, RecordJointOrder
from walker.estimation.orientation import OrientationFilter
from walker.estimation.support import SupportTracker
from walker.estimation.velocity import FilteredDifference
from walker.estimation.zmp import ZMPMeasurement, measure_zmp, measure_zmp_clipped
from walker.frozen import frozen_result, make
from walker.gait.footsteps import Side, other_side
from walker.interfaces import FSR_ORDER, SensorRecord
from walker.kinematics.robot import RobotKinematics


@dataclass(frozen=True)
class SensorFrames:
    """Names of the model frames the sensors sit at (robot-specific, everything else is generic)."""

    imu: str
    left_sole: str
    right_sole: str
    left_fsr: tuple[str, str, str, str]  # in walker.interfaces.FSR_ORDER (FL, FR, RL, RR)
    right_fsr: tuple[str, str, str, str]
    # [m] optional (4, 3) points in the sole frame, FSR_ORDER, where each FSR's reading acts when that is not the
    # FSR frame itself (a simulated sole whose contact loads its corners, e.g. the nao_like model; see
    # walker.model.nao_like_spec.fsr_load_points). None: the FSR frames' positions.
    left_fsr_points: tuple[tuple[float, float, float], ...] | None = None
    right_fsr_points: tuple[tuple[float, float, float], ...] | None = None

    def __post_init__(self) -> None:
        for name in ("left_fsr", "right_fsr"):
            value = tuple(getattr(self, name))
            if len(value) != len(FSR_ORDER):
                raise ConfigError(
                    f"SensorFrames.{name} needs {len(FSR_ORDER)} frame names in the order "
                    f"{', '.join(FSR_ORDER)}; got {len(value)}"
                )
            object.__setattr__(self, name, value)
        for name in ("left_fsr_points", "right_fsr_points"):
            pts = getattr(self, name)
            if pts is None:
                continue
            arr = np.asarray(pts, dtype=float)
            if arr.shape != (len(FSR_ORDER), 3) or not np.all(np.isfinite(arr)):
                raise ConfigError(
                    f"SensorFrames.{name} needs {len(FSR_ORDER)} finite (x, y, z) points in the sole frame "
                    f"in the order {', '.join(FSR_ORDER)}; got shape {arr.shape}"
                )
            object.__setattr__(self, name, tuple(tuple(float(v) for v in row) for row in arr))


@dataclass(frozen=True)
class EstimatorConfig:
    frames: SensorFrames
    min_contact_force: float = 1.0  # [N] a foot (or the robot) with less load is in the air
    support_hysteresis: float = 0.1  # [-] half-width of the load-share band around 1/2
    com_velocity_cutoff: float = 10.0  # [Hz] low-pass of the CoM finite difference
    ground_height: float = 0.0  # [m] z of the anchors taken at support changes (flat ground)
    # [-] leg odometry averages a double support's ticks in which each foot carries at least this share of the load
    # (a lightly loaded foot that has just touched down can still slide into place)
    odometry_min_share: float = 0.25
    # [s] time constant of the complementary filter of the IMU's orientation and gyro (0 = the reported
    # orientation as it is; walker.estimation.orientation)
    orientation_time_constant: float = 0.1
    touchdown_force: float = 13.0  # [N] a foot carrying at least this load counts as loaded (Estimate.loaded)

    def __post_init__(self) -> None:
        check_range("EstimatorConfig.min_contact_force", self.min_contact_force, 0.0, lo_open=True, unit="N")
        check_range(
            "EstimatorConfig.support_hysteresis",
            self.support_hysteresis,
            0.0,
            0.5,
            lo_open=True,
            hi_open=True,
        )
        check_range("EstimatorConfig.com_velocity_cutoff", self.com_velocity_cutoff, 0.0, lo_open=True, unit="Hz")
        check_finite("EstimatorConfig.ground_height", self.ground_height)
        check_range("EstimatorConfig.odometry_min_share", self.odometry_min_share, 0.0, 0.5, hi_open=True)
        check_range("EstimatorConfig.orientation_time_constant", self.orientation_time_constant, 0.0, 10.0, unit="s")
        check_range("EstimatorConfig.touchdown_force", self.touchdown_force, 0.0, lo_open=True, unit="N")


@frozen_result  # built by StateEstimator.update
@dataclass(frozen=True)
class Estimate:
    """Everything estimated at one tick (world frame)."""

    t: float  # [s] time of the sensor record
    support: Side
    support_changed: bool
    base: BaseEstimate
    com: np.ndarray  # [m] (3,)
    com_velocity: np.ndarray  # [m/s] (3,)
    zmp: ZMPMeasurement
    soles: dict[str, np.ndarray]  # side -> (4, 4) world placement of the sole frame
    # [m] (3,) the CoM by leg odometry (world frame): as ``com`` but with the support sole where the kinematics
    # put it at each support change, whatever anchors the caller imposes (equal to ``com`` when it imposes none)
    com_odometry: np.ndarray | None = None
    loaded: frozenset[str] = frozenset()  # the feet carrying at least EstimatorConfig.touchdown_force

    @property
    def q(self) -> np.ndarray:
        return self.base.q

    def plane(self, axis: str) -> np.ndarray | None:
        """The observer measurement y = (c, p) of plane ``axis`` ('x' or 'y'), or None without a ZMP."""
        check_choice("axis", axis, ("x", "y"))
        if self.zmp.zmp is None:
            return None
        k = 0 if axis == "x" else 1
        return np.array([self.com[k], self.zmp.zmp[k]])

    @property
    def y_x(self) -> np.ndarray | None:
        return self.plane("x")

    @property
    def y_y(self) -> np.ndarray | None:
        return self.plane("y")


class StateEstimator:
    """Sensor record in, :class:`Estimate` out (module docstring).

    Args:
        robot: kinematics whose model holds the frames named in ``config.frames``.
        config: frame names and filter settings.
        left_sole, right_sole: [m] world positions of the standing soles (the initial anchors).
        initial_support: support foot at start; by default the more loaded one at the first record.
    """

    def __init__(
        self,
        robot: RobotKinematics,
        config: EstimatorConfig,
        left_sole: Sequence[float] | np.ndarray,
        right_sole: Sequence[float] | np.ndarray,
        initial_support: Side | None = None,
    ) -> None:
        fr = config.frames
        self.robot, self.config = robot, config
        self._base = FloatingBaseEstimator(
            robot, fr.imu, fr.left_sole, fr.right_sole, points=(*fr.left_fsr, *fr.right_fsr)
        )
        sole_points: tuple[tuple[Side, object], ...] = (("left", fr.left_fsr_points), ("right", fr.right_fsr_points))
        for side, pts in sole_points:
            if pts is not None:
                offset = 0 if side == "left" else len(FSR_ORDER)
                self._base.set_sole_points(side, np.arange(offset, offset + len(FSR_ORDER)), np.asarray(pts))
        self._anchors: dict[str, np.ndarray] = {}
        self.set_anchor("left", left_sole)
        self.set_anchor("right", right_sole)
        self._odometry_soles = {side: p.copy() for side, p in self._anchors.items()}  # world soles by leg odometry
        # sum and count of the other sole's offset from the support sole over this double support (odometry)
        self._offset_sum: list[float] = [0.0, 0.0, 0.0]
        self._offset_n = 0
        self._tracker = SupportTracker(config.support_hysteresis, config.min_contact_force, initial_support)
        self._velocity = FilteredDifference(config.com_velocity_cutoff)
        tau = config.orientation_time_constant
        self._orientation = OrientationFilter(tau, "EstimatorConfig.orientation_time_constant")
        self._map: RecordJointOrder | None = None

    @property
    def anchors(self) -> dict[str, np.ndarray]:
        """side -> world position of the sole while it supports (module docstring; change it with
        :meth:`set_anchor`)."""
        return self._anchors

    @property
    def odometry(self) -> dict[str, np.ndarray]:
        """side -> world position of the sole by leg odometry."""
        return self._odometry_soles

    def set_anchor(self, side: Side, p_world_sole: Sequence[float] | np.ndarray) -> None:
        """Set where sole ``side`` is in the world (e.g. its planned footstep at touch-down)."""
        p = _sole_position(side, p_world_sole)
        self._anchors[side] = p.copy()

    def _odometry(
        self, support: Side, previous: Side, changed: bool, soles: dict, force_l: float, force_r: float
    ) -> None:
        """Average the other sole's offset from ``previous`` over the double support; chain it at a switch."""
        other = other_side(previous)  # == support after a switch
        cfg = self.config
        weaker = min(force_l, force_r)
        planted = weaker >= cfg.min_contact_force and weaker >= cfg.odometry_min_share * (force_l + force_r)
        if not planted:
            # a new double support starts when both feet carry their share again; a switch outside one chains
            # this tick's offset alone
            self._offset_n = 0
            if not changed:
                return
        ox, oy, oz = (soles[other][:3, 3] - soles[previous][:3, 3]).tolist()
        if self._offset_n == 0:
            self._offset_sum = [ox, oy, oz]
        else:
            sx, sy, sz = self._offset_sum
            self._offset_sum = [sx + ox, sy + oy, sz + oz]
        self._offset_n += 1
        if changed:
            p_new = self._odometry_soles[previous] + np.array(self._offset_sum) / self._offset_n
            p_new[2] = cfg.ground_height
            self._odometry_soles[support] = p_new
            self._offset_n = 0  # the offsets after the switch are of the other sole

    def _joint_order(self, record: SensorRecord) -> tuple[RecordJointOrder, bool]:
        """The map of the record's joint order onto the robot's (kept in :attr:`_map`), and whether it is new (the
        first record, or a record that names its joints otherwise)."""
        order, names = self._map, record.joint_names
        # the very tuple of the last record (a simulator hands out one), or the same names
        if order is not None and (names is order.names or order.names == tuple(names)):
            return order, False
        self._map = RecordJointOrder(self.robot, record.joint_names)
        return self._map, True

    def _joints(self, record: SensorRecord) -> np.ndarray:
        return self._joint_order(record)[0](record.q)

    def update(
        self,
        record: SensorRecord,
        p_world_support: Sequence[float] | np.ndarray | None = None,
        p_world_soles: Mapping[Any, np.ndarray] | None = None,
    ) -> Estimate:
        """Estimate from one sensor record; ``p_world_support`` overrides the support sole's anchor, and
        ``p_world_soles`` (side -> position) gives both soles' anchors, used for whichever foot supports (a
        walker that references everything to its footstep plan)."""
        joints = self._joints(record)
        imu_quat = self._orientation.update(record.t, record.imu_quat, record.imu_gyro)
        f_l = np.maximum(np.asarray(record.fsr_left, dtype=float), 0.0)
        f_r = np.maximum(np.asarray(record.fsr_right, dtype=float), 0.0)
        previous = self._tracker.support
        force_l, force_r = float(_sum(f_l)), float(_sum(f_r))  # ndarray.sum without its Python wrapper
        support, changed = self._tracker.update(force_l, force_r)
        if p_world_soles is not None and p_world_support is None:
            p_world_support = p_world_soles[support]
        if changed and p_world_support is None and previous is not None:
            # Continuity across the switch: place the new support sole where the old reference puts it now.
            _, soles, _ = self._base.update(joints, imu_quat, previous, self._anchors[previous])
            p_new = soles[support][:3, 3].copy()
            p_new[2] = self.config.ground_height
            self._anchors[support] = p_new
        hold = changed
        if p_world_support is not None:
            p = np.asarray(p_world_support, dtype=float)
            anchor = self._anchors[support]
            # a stance foot's anchor stays the same for many ticks: bit for bit the same, it is kept as it is
            if p.shape != (3,) or p.tobytes() != anchor.tobytes():
                hold = hold or p.tolist() != anchor.tolist()  # np.array_equal for (3,) vectors
                self.set_anchor(support, p)
        base, soles, points = self._base.update(joints, imu_quat, support, self._anchors[support])
        if previous is not None:
            self._odometry(support, previous, changed, soles, force_l, force_r)
        com_odometry = base.com + (self._odometry_soles[support] - self._anchors[support])
        if f_l.shape == f_r.shape == (len(FSR_ORDER),):
            zmp = measure_zmp_clipped(f_l, f_r, points[:4], points[4:], force_l, force_r, self.config.min_contact_force)
        else:  # the checks of measure_zmp name the wrong count
            zmp = measure_zmp(f_l, f_r, points[:4], points[4:], self.config.min_contact_force)
        v = self._velocity.update(record.t, base.com, hold=hold)
        threshold = self.config.touchdown_force
        loaded = _LOADED[(force_l >= threshold, force_r >= threshold)]
        return make(
            Estimate,
            {
                "t": record.t,
                "support": support,
                "support_changed": changed,
                "base": base,
                "com": base.com,
                "com_velocity": v,
                "zmp": zmp,
                "soles": soles,
                "com_odometry": com_odometry,
                "loaded": loaded,
            },
        )


_sum = np.add.reduce
# Estimate.loaded by (left loaded, right loaded)
_LOADED = {
    (False, False): frozenset(),
    (True, False): frozenset(("left",)),
    (False, True): frozenset(("right",)),
    (True, True): frozenset(("left", "right")),
}


def _sole_position(side: Side, p_world_sole: Sequence[float] | np.ndarray) -> np.ndarray:
    """``p_world_sole`` as a float array, checked: a side, (x, y, z), finite (:meth:`StateEstimator.set_anchor`)."""
    check_choice("side", side, ("left", "right"))
    p = np.asarray(p_world_sole, dtype=float)
    if p.shape != (3,):
        raise ConfigError(f"sole position must be (x, y, z), got shape {p.shape}")
    x, y, z = p.tolist()
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        check_finite(f"{side} sole position", p)
    return p
