"""A plant without MuJoCo: ideal servos on a rigid robot on flat ground, in Pinocchio only.

:class:`KinematicPlant` stands in for a simulator behind the walker's sensor/command interface
(:mod:`walker.interfaces`): it fills a :class:`~walker.interfaces.SensorRecord` each control tick and applies the
:class:`~walker.interfaces.JointCommand` it gets back. It has no dynamics, which makes it a reference for what the
controller does when the physics is out of the way, and the smallest example of driving the walker from a loop
of one's own (a different simulator, a robot's motion thread).

The model, per tick of ``dt``:

- **Joints** take the command's targets at once (ideal servos: no lag, no compliance), within their limits; or,
  with ``servo_time_constants``, follow them as first-order servos (dq/dt = (r - q) / tau per joint, the targets
  r ramped linearly over each tick as the MuJoCo loop ramps them): the lag of a position servo, kv / kp, without
  its compliance or the contacts' softness.
- **Base.** The robot is rigid on a flat floor at z = 0. One planted sole, the *anchor*, stays where it is; the
  base is placed from it by the leg kinematics. When the kinematics would push the other foot into the floor,
  the robot settles onto that foot: it becomes the anchor, lifted straight up onto the floor (its x, y and tilt
  kept, so the CoM does not jump). A foot is in contact while its sole is within ``contact_tolerance`` of the
  floor.
- **Sensors one tick late.** The plant keeps its last three configurations; the sensors describe the middle one,
  its rates and accelerations the central differences over the three. So the record a tick reads is of the
  previous tick (``sensor_delay_frames = 1`` is exact, :func:`walker_config`).
- **Ground reaction.** The ZMP is the cart-table model's, p = c - (c_z / g) c_dd in each horizontal axis, c_dd
  the CoM's acceleration; the normal force is m (g + c_dd_z). In double support it is shared between the feet in
  contact by where p lies along the segment between their sole centres; each share acts at its sole centre plus
  the same offset (so the total acts at p). A share's centre of pressure is clipped into its foot's FSR rectangle:
  a CoM motion that asks for a ZMP outside the support counts in :attr:`KinematicPlant.tipping` (a real robot
  would tip; this one cannot fall).
- **FSRs** read each foot's share split over its four sensor points so that their force-weighted mean is the
  share's centre of pressure (bilinear weights over the points' bounding rectangle in the sole frame, exact for
  a rectangular layout, corrected to the point for any other).
- **IMU**: the orientation of the IMU frame; the body rate from the rotation across the three configurations, in
  the IMU frame; the specific force R^T (a + g e_z), a the IMU's acceleration.

Only ``RobotSetup`` (the Pinocchio kinematics and the sensor frame names) is needed: any robot the walker can be
set up for runs on it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from walker.control.compliance import split_between_feet
from walker.control.config import WalkerConfig
from walker.control.robot_setup import RobotSetup
from walker.errors import ConfigError, DivergenceError, check_range
from walker.estimation.base import RecordJointOrder
from walker.interfaces import Controller, JointCommand, SensorRecord
from walker.kinematics import RobotKinematics, flat_on_ground

SIDES = ("left", "right")


@dataclass(frozen=True)
class PlantState:
    """What the plant knows of the robot at one time (ground truth, for logs and checks)."""

    t: float  # [s]
    q: np.ndarray  # Pinocchio configuration (base placement, joint angles)
    com: np.ndarray  # [m] (3,) CoM in the world
    zmp: np.ndarray  # [m] (2,) cart-table ZMP
    soles: dict[str, pin.SE3]  # world placements of the sole frames
    contact: dict[str, bool]  # feet within the contact tolerance of the floor
    anchor: str  # the planted foot the base is placed from
    fsr: dict[str, np.ndarray]  # [N] (4,) readings per foot, FSR_ORDER


class KinematicPlant:
    """Ideal servos, a rigid robot on a flat floor, and cart-table ground reaction (module docstring).

    Args:
        setup: the robot (its kinematics and sensor frames).
        dt: [s] control period: one :meth:`apply` advances the plant by it.
        q: the starting configuration (default ``setup.q_stand``); both soles must be on the floor, flat.
        gravity: [m/s^2].
        contact_tolerance: [m] height of a sole above the floor that still counts as contact.
        servo_time_constants: [s] (n_joints,) first-order lag of each joint's servo, in the robot's joint order
            (e.g. ``setup.servo_lags()``, kv / kp); None (or 0 for a joint): ideal.
    """

    def __init__(
        self,
        setup: RobotSetup,
        dt: float = 0.01,
        q: np.ndarray | None = None,
        gravity: float = 9.81,
        contact_tolerance: float = 0.001,
        servo_time_constants: np.ndarray | None = None,
    ) -> None:
        check_range("plant.dt", dt, 0.0005, 0.05, unit="s")
        check_range("plant.gravity", gravity, 0.0, 100.0, lo_open=True, unit="m/s^2")
        check_range("plant.contact_tolerance", contact_tolerance, 0.0, 0.02, lo_open=True, unit="m")
        self.setup, self.dt, self.gravity, self.tolerance = setup, float(dt), float(gravity), float(contact_tolerance)
        kin = setup.kinematics
        self.model = kin.model
        self.data = kin.model.createData()
        self.joint_names = kin.joint_names
        self.mass = kin.mass
        frames = setup.frames
        fid = kin.frame_id
        self._sole = {"left": fid(frames.left_sole), "right": fid(frames.right_sole)}
        self._imu = fid(frames.imu)
        self._fsr_points = {
            side: self._sensor_points(kin, side, names, points)
            for side, names, points in (
                ("left", frames.left_fsr, frames.left_fsr_points),
                ("right", frames.right_fsr, frames.right_fsr_points),
            )
        }
        q0 = kin.check_configuration(setup.q_stand if q is None else q).copy()
        self._forward(q0)
        for side in SIDES:
            M = self.data.oMf[self._sole[side]]
            if abs(M.translation[2]) > self.tolerance or M.rotation[2, 2] < np.cos(np.radians(1.0)):
                raise ConfigError(
                    f"KinematicPlant needs both soles flat on the floor at the start; the {side} sole is at "
                    f"z = {M.translation[2]:.4f} m, tilted {np.degrees(np.arccos(min(M.rotation[2, 2], 1.0))):.2f} deg"
                )
        self._servo_decay: np.ndarray | None = None
        self._servo_tau: np.ndarray | None = None
        if servo_time_constants is not None:
            tau = np.asarray(servo_time_constants, dtype=float)
            if tau.shape != (len(self.joint_names),) or not np.all(np.isfinite(tau)) or np.any(tau < 0.0):
                raise ConfigError(
                    f"plant.servo_time_constants needs {len(self.joint_names)} finite values >= 0 s in the order of "
                    f"the robot's joints; got shape {tau.shape}"
                )
            self._servo_tau = tau
            self._servo_decay = np.exp(-self.dt / np.maximum(tau, 1e-300))  # 0 for tau = 0: an ideal joint
        self._target = q0[7:].copy()  # the last command's targets (the ramp's start)
        self._order: RecordJointOrder | None = None  # the last command's joint order onto the robot's
        self.q = q0
        self.anchor = "left"
        self._anchor_pose = flat_on_ground(self.data.oMf[self._sole["left"]])
        self._place()
        self.tipping = 0  # records whose ZMP had to be clipped into the support
        # the last three configurations (the sensors describe the middle one): the start and, at rest before it,
        # the same at -dt and -2 dt; the first record is thus of -dt, one frame before the walker's first tick
        start = self._snapshot(0.0)
        self._history = [dataclasses.replace(start, t=-2.0 * self.dt), dataclasses.replace(start, t=-self.dt), start]
        self.state = self._observe()

    # ------------------------------------------------------------------------------------------ model

    def _sensor_points(
        self,
        kin: RobotKinematics,
        side: str,
        names: tuple[str, ...],
        points: tuple[tuple[float, float, float], ...] | None,
    ) -> np.ndarray:
        """The four FSR points (4, 3) of foot ``side`` in its sole frame: given, or where the FSR frames are."""
        if points is not None:
            return np.array(points, dtype=float)
        fids = [kin.frame_id(n) for n in names]
        self._forward(self.setup.q_stand)  # the plant's own data: the walker may share the setup's kinematics
        sole = self.data.oMf[self._sole[side]]
        return np.array([sole.actInv(self.data.oMf[f].translation) for f in fids])

    def _forward(self, q: np.ndarray) -> None:
        pin.forwardKinematics(self.model, self.data, q)
        pin.centerOfMass(self.model, self.data, pin.KinematicLevel.POSITION, False)
        pin.updateFramePlacements(self.model, self.data)

    def _place(self) -> None:
        """Put the base where the anchor sole is at its pose; roll onto the other foot if that went under (once:
        placed from the new anchor, the old one is above the floor)."""
        for _ in range(2):
            self._forward(self.q)
            M_world_base = self._anchor_pose * self.data.oMf[self._sole[self.anchor]].inverse() * self.data.oMi[1]
            self.q[:3] = M_world_base.translation
            self.q[3:7] = pin.Quaternion(M_world_base.rotation).normalized().coeffs()
            self._forward(self.q)
            other = "right" if self.anchor == "left" else "left"
            M_other = self.data.oMf[self._sole[other]]
            if M_other.translation[2] >= 0.0:
                return
            # the robot settles onto that foot: lifted straight up by how far it went under, nothing else moves
            # (a snap of its tilt or place would jump the CoM, and the cart-table ZMP with it)
            self.anchor, self._anchor_pose = other, pin.SE3(M_other.rotation, M_other.translation * [1.0, 1.0, 0.0])

    # ------------------------------------------------------------------------------------------ ticking

    def apply(self, command: JointCommand) -> PlantState:
        """Take the command's joint targets and advance the plant by ``dt``; returns the new state."""
        names = tuple(command.joint_names)
        if self._order is None or self._order.names != names:
            self._order = RecordJointOrder(self.setup.kinematics, names, source="the JointCommand")
        targets = self._order(command.q_target)
        if not np.all(np.isfinite(targets)):
            bad = [n for n, v in zip(self.joint_names, targets, strict=True) if not np.isfinite(v)]
            raise ConfigError(f"JointCommand has non-finite targets for {bad}")
        kin = self.setup.kinematics
        targets = np.minimum(np.maximum(targets, kin.lower_limits), kin.upper_limits)
        if self._servo_decay is None:
            self.q[7:] = targets
        else:
            # first-order servos tracking the targets ramped linearly over the tick (as the MuJoCo loop ramps
            # them): dq/dt = (r(t) - q) / tau, r from the last targets to these, solved exactly over dt
            a, tau = self._servo_decay, self._servo_tau
            slope_tau = (targets - self._target) / self.dt * tau
            self.q[7:] = targets - slope_tau + (self.q[7:] - self._target + slope_tau) * a
        self._target = targets
        self._place()
        self._history = [*self._history[1:], self._snapshot(self._history[-1].t + self.dt)]
        self.state = self._observe()
        return self.state

    def _snapshot(self, t: float) -> _Snapshot:
        imu = self.data.oMf[self._imu]
        soles = {side: pin.SE3(self.data.oMf[self._sole[side]]) for side in SIDES}
        return _Snapshot(
            t, self.q.copy(), self.data.com[0].copy(), imu.translation.copy(), imu.rotation.copy(), soles, self.anchor
        )

    def _observe(self) -> PlantState:
        """The state of the middle snapshot, its derivatives by central differences over the three."""
        before, now, after = self._history
        dt, g = self.dt, self.gravity
        acc_com = (after.com - 2.0 * now.com + before.com) / (dt * dt)
        zmp = now.com[:2] - (now.com[2] / g) * acc_com[:2]
        soles = now.soles
        contact = {side: abs(float(soles[side].translation[2])) <= self.tolerance for side in SIDES}
        contact[now.anchor] = True
        force = max(self.mass * (g + float(acc_com[2])), 0.0)
        fsr = self._fsr_readings(soles, contact, zmp, force)
        return PlantState(now.t, now.q, now.com, zmp, soles, contact, now.anchor, fsr)

    def _fsr_readings(
        self, soles: dict[str, pin.SE3], contact: dict[str, bool], zmp: np.ndarray, force: float
    ) -> dict[str, np.ndarray]:
        feet = [side for side in SIDES if contact[side]]
        shares = {side: 0.0 for side in SIDES}
        centre = {side: soles[side].act(self._fsr_points[side].mean(axis=0))[:2] for side in SIDES}
        if len(feet) == 1:
            shares[feet[0]] = 1.0
            offset = zmp - centre[feet[0]]
        else:  # as the walker's servo feed-forward shares its expected ground force
            alpha, offset = split_between_feet(zmp, centre["left"], centre["right"])
            shares["left"], shares["right"] = alpha, 1.0 - alpha
        readings = {}
        clipped = False
        for side in SIDES:
            if shares[side] <= 0.0:
                readings[side] = np.zeros(4)
                continue
            M = soles[side]
            cop_world = np.array([*(centre[side] + offset), M.translation[2]])
            local = M.actInv(cop_world)[:2]
            weights, was_clipped = _weights(self._fsr_points[side][:, :2], local)
            clipped |= was_clipped
            readings[side] = shares[side] * force * weights
        self.tipping += int(clipped)
        return readings

    def record(self) -> SensorRecord:
        """The sensors, exact, of the state one tick ago (:attr:`state`: the last one whose ZMP is known).

        A walker on this plant should take its sensors as one frame late (``sensor_delay_frames = 1``,
        :func:`walker_config`); wrap the plant in a sensor model for noise or more delay."""
        before, now, after = self._history
        s, dt = self.state, self.dt
        acc = (after.p_imu - 2.0 * now.p_imu + before.p_imu) / (dt * dt)
        quat = pin.Quaternion(now.R_imu).normalized()
        return SensorRecord(
            now.t,
            self.joint_names,
            now.q[7:].copy(),
            (after.q[7:] - before.q[7:]) / (2.0 * dt),
            np.array([quat.w, quat.x, quat.y, quat.z]),
            np.asarray(pin.log3(before.R_imu.T @ after.R_imu), dtype=float) / (2.0 * dt),  # body rate, IMU frame
            now.R_imu.T @ (acc + np.array([0.0, 0.0, self.gravity])),
            s.fsr["left"].copy(),
            s.fsr["right"].copy(),
        )

    @property
    def t(self) -> float:
        """[s] the plant's time: that of its newest configuration (the sensors are one tick older)."""
        return self._history[-1].t


def run_kinematic(
    controller: Controller,
    plant: KinematicPlant,
    duration: float,
    sensors: Callable[[SensorRecord], SensorRecord] | None = None,
    progress: object = None,
) -> dict[str, np.ndarray]:
    """Drive ``controller`` on ``plant`` for ``duration`` seconds; one row per control tick, as
    :func:`walker.sim.run_closed_loop` logs it: ``t`` the tick's time, the plant's truth of that time
    (``com_true_x/y/z``, ``zmp_true_x/y``, ``force_left/right``, ``foot_left/right_x/y/z``, ``anchor_left`` 1 or 0,
    ``contact_left/right`` 1 or 0, ``tipping`` the count so far, ``push_fx/fy`` zero) and the controller's ``info``
    columns. ``sensors`` maps each of the plant's records to what the controller sees, e.g. the ``push`` of a
    :class:`walker.sim.sensor_model.DelayedNoisySensors` for the Nao's delay and noise (that module is free of
    MuJoCo); the walker's ``sensor_delay_frames`` is then 1 + its delay. ``progress``: a progress bar updated once
    per tick (its ``update(1)``). A :class:`~walker.errors.DivergenceError` of the controller is raised with the
    log up to the tick before in its ``columns``."""
    check_range("duration", duration, 0.0, 3600.0, lo_open=True, unit="s")
    dt = getattr(controller, "dt", None)  # a WalkingController's control period
    if isinstance(dt, float) and abs(dt - plant.dt) > 1e-12:
        raise ConfigError(f"the controller ticks every {dt:g} s but the plant every plant.dt = {plant.dt:g} s")
    rows: list[dict[str, float]] = []
    for _ in range(math.floor(duration / plant.dt + 1e-9)):
        record = plant.record()
        try:
            command = controller.step(record if sensors is None else sensors(record))
        except DivergenceError as exc:
            exc.columns = _columns(rows)
            raise
        s = plant.apply(command)  # the state of the tick's own time: the newest configuration is one tick on
        row = {
            "t": s.t,
            "com_true_x": float(s.com[0]),
            "com_true_y": float(s.com[1]),
            "com_true_z": float(s.com[2]),
            "zmp_true_x": float(s.zmp[0]),
            "zmp_true_y": float(s.zmp[1]),
            "force_left": float(s.fsr["left"].sum()),
            "force_right": float(s.fsr["right"].sum()),
        }
        for side in SIDES:
            x, y, z = s.soles[side].translation.tolist()
            row[f"foot_{side}_x"], row[f"foot_{side}_y"], row[f"foot_{side}_z"] = x, y, z
            row[f"contact_{side}"] = float(s.contact[side])
        row["anchor_left"] = float(s.anchor == "left")
        row["tipping"] = float(plant.tipping)
        row["push_fx"] = row["push_fy"] = 0.0  # the log layout of run_closed_loop; this plant takes no pushes
        row.update(command.info)
        rows.append(row)
        if progress is not None:
            progress.update(1)  # type: ignore[attr-defined]
    return _columns(rows)


def _columns(rows: list[dict[str, float]]) -> dict[str, np.ndarray]:
    keys = dict.fromkeys(k for r in rows for k in r) if rows else {"t": None}  # a signal appearing later: NaN before
    return {k: np.array([r.get(k, np.nan) for r in rows], dtype=float) for k in keys}


@dataclass(frozen=True)
class _Snapshot:
    t: float
    q: np.ndarray
    com: np.ndarray
    p_imu: np.ndarray
    R_imu: np.ndarray
    soles: dict[str, pin.SE3]
    anchor: str


def walker_config(**changes: object) -> WalkerConfig:
    """Walker settings for this plant: sensors one frame late, no servo lead, lag or compliance to make up for,
    and the whole-body LIPM (the plant's ZMP is the cart-table one of the whole-body CoM); ``changes`` override."""
    settings: dict[str, object] = dict(
        sensor_delay_frames=1,
        servo_delay_frames=0,
        servo_lead_frames=0,
        servo_feedforward=0.0,
        velocity_feedforward=0.0,
        foot_mass=0.0,
    )
    settings.update(changes)
    return WalkerConfig(**settings)  # type: ignore[arg-type]


def _weights(points: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, bool]:
    """Non-negative weights (4,) summing to 1 of the (4, 2) points FL, FR, RL, RR whose weighted mean is ``p``
    (clipped into the points' bounding rectangle first; True if it had to be)."""
    front, rear = max(points[0, 0], points[1, 0]), min(points[2, 0], points[3, 0])
    left, right = max(points[0, 1], points[2, 1]), min(points[1, 1], points[3, 1])
    x = min(max(float(p[0]), rear), front)
    y = min(max(float(p[1]), right), left)
    clipped = x != float(p[0]) or y != float(p[1])
    u = (x - rear) / (front - rear)
    v = (y - right) / (left - right)
    w = np.array([u * v, u * (1.0 - v), (1.0 - u) * v, (1.0 - u) * (1.0 - v)])
    # the least change of w that puts the weighted mean at (x, y) for points off the rectangle's corners
    A = np.vstack([np.ones(4), points.T])
    residual = np.array([1.0, x, y]) - A @ w
    if np.abs(residual).max() > 1e-12:
        w = w + A.T @ np.linalg.solve(A @ A.T, residual)
        w = np.maximum(w, 0.0)
        w /= w.sum()
    return w, clipped
