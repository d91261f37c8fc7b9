"""The whole-body walker in MuJoCo for tests and benchmarks: one call from a walking command to a log and its
balance metrics (issue 4, "Must show").

:class:`TruthProbe` wraps a controller and adds ground-truth columns that only the simulator knows (sole tilt,
each loaded foot's contact centre of pressure in its sole frame and its distance to the sole's edge) and the
estimator's leg-odometry anchor of its support sole; the controller itself never sees the truth.
:func:`walk_metrics` turns a log into the numbers the issue asks for.

The world-frame CoM estimate (leg odometry) is the support sole's anchor plus the CoM relative to that sole from
the encoders and the IMU. The anchor is where the kinematics put the sole when it took over the support, so it is
off by however far the feet have slid on the floor since the start: small per step (the slip metric) but summed
over every step, and invisible to encoders, IMU and FSRs. :func:`walk_metrics` therefore reports the CoM error
twice: in the world (``com_error_max``, drift included) and relative to the support sole (``com_rel_error_max``,
what the walker balances with: its plan's frame takes the sole where the plan has it), with the anchor's own
error (``anchor_error_max``) beside them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from walker.control import WalkerConfig, WalkingController, nao_like_setup
from walker.experiments.metrics import align_measurements, zmp_error
from walker.gait import WalkCommand
from walker.interfaces import JointCommand, SensorRecord
from walker.model.nao_like_spec import fsr_load_points
from walker.sim.closed_loop import LoopConfig, LoopResult, run_closed_loop
from walker.sim.mujoco_model import keyframe_data, load_mujoco
from walker.sim.mujoco_sensors import MujocoSensors
from walker.sim.sensor_model import SensorModel

CONTACT_FORCE = 5.0  # [N] a foot with more vertical load than this is "on the ground" for tilt, slip and CoP


def _sole_box(side: str) -> tuple[float, float, float, float]:
    pts = np.array(fsr_load_points("L" if side == "left" else "R"))
    return float(pts[:, 0].min()), float(pts[:, 0].max()), float(pts[:, 1].min()), float(pts[:, 1].max())


class TruthProbe:
    """A controller wrapper adding simulator-truth columns to each tick's info (for metrics, never fed back).

    Columns: ``tilt_left/right`` [deg] angle between the sole normal and the world z; ``cop_margin_left/right``
    [m] distance of the foot's contact CoP inside its sole rectangle (negative: outside; NaN when the foot
    carries less than ``CONTACT_FORCE``); ``odo_support_left`` (1 left, 0 right) and ``odo_sole_x/y`` [m], the
    estimator's support sole and its leg-odometry anchor, both of the sensor record's time.
    """

    def __init__(self, controller: WalkingController, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.controller, self.data = controller, data
        self.sensors = MujocoSensors(model)
        self.sites = {
            s: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n)
            for s, n in (("left", "l_sole"), ("right", "r_sole"))
        }
        self.boxes = {s: _sole_box(s) for s in self.sites}

    def step(self, record: SensorRecord) -> JointCommand:
        cmd = self.controller.step(record)
        truth = self.sensors.truth(self.data)
        for i, (side, sid) in enumerate(self.sites.items()):
            R = self.data.site_xmat[sid].reshape(3, 3)
            cmd.info[f"tilt_{side}"] = float(np.degrees(np.arccos(np.clip(R[2, 2], -1.0, 1.0))))
            margin = np.nan
            if truth.foot_force[i] > CONTACT_FORCE:
                local = R.T @ (truth.foot_cop[i] - self.data.site_xpos[sid])
                x0, x1, y0, y1 = self.boxes[side]
                margin = float(min(local[0] - x0, x1 - local[0], local[1] - y0, y1 - local[1]))
            cmd.info[f"cop_margin_{side}"] = margin
        est = self.controller.estimate
        if est is not None:
            anchor = self.controller.estimator.odometry[est.support]
            cmd.info["odo_support_left"] = 1.0 if est.support == "left" else 0.0
            cmd.info["odo_sole_x"], cmd.info["odo_sole_y"] = float(anchor[0]), float(anchor[1])
        return cmd


def plan_walk(command: WalkCommand | Sequence[tuple[float, WalkCommand]], duration: float, t_start: float = 0.5):
    """The footstep plan of a walk from the stand pose that ends standing within ``duration``."""
    setup = nao_like_setup()
    return setup, setup.plan_walk(command, duration, t_start)


def run_walk(
    command: WalkCommand | Sequence[tuple[float, WalkCommand]],
    duration: float,
    *,
    physics_dt: float = 0.001,
    seed: int = 0,
    config: WalkerConfig | None = None,
    sensor_model: SensorModel | None = None,
    probe: bool = True,
) -> tuple[LoopResult, WalkingController]:
    """Walk ``command`` (or a schedule) in MuJoCo for ``duration`` seconds from the stand keyframe."""
    setup, plan = plan_walk(command, duration)
    ctrl = WalkingController(setup, plan, config)
    model = load_mujoco("nao_like")
    data = keyframe_data(model)
    runner = TruthProbe(ctrl, model, data) if probe else ctrl
    res = run_closed_loop(
        model,
        data,
        runner,
        config=LoopConfig(physics_dt=physics_dt, duration=duration),
        sensor_model=SensorModel() if sensor_model is None else sensor_model,
        seed=seed,
    )
    return res, ctrl


@dataclass(frozen=True)
class WalkMetrics:
    zmp_error_median: float  # [m] |measured ZMP - reference|, measurement realigned by the sensor delay
    zmp_error_p99: float  # [m]
    tilt_max: float  # [deg] largest sole tilt of a loaded foot
    slip_max: float  # [m] largest horizontal sole travel during one ground contact
    cop_margin_min: float  # [m] smallest distance of a loaded foot's contact CoP inside its sole
    distance: float  # [m] true CoM travel in the plane
    # [m] largest |estimated - true| CoM in the plane, the estimate realigned by the delay (NaN without the
    # TruthProbe's odometry columns): world frame by leg odometry; relative to the support sole; the anchor of
    # the support sole (the sum of the feet's slides since the start, module docstring)
    com_error_max: float = float("nan")
    com_rel_error_max: float = float("nan")
    anchor_error_max: float = float("nan")


def _slip(x: np.ndarray, y: np.ndarray, loaded: np.ndarray) -> float:
    worst, start = 0.0, None
    for i, on in enumerate(loaded):
        if on and start is None:
            start = i
        if on:
            worst = max(worst, float(np.hypot(x[i] - x[start], y[i] - y[start])))
        else:
            start = None
    return worst


def walk_metrics(c: dict[str, np.ndarray], delay: int = 3, skip: float = 0.0) -> WalkMetrics:
    """Metrics of a log from :func:`run_walk` (columns of :class:`LoopResult`), ignoring the first ``skip`` s."""
    k0 = int(np.searchsorted(c["t"], skip))
    aligned = dict(c)
    align_measurements(aligned, delay)
    err = zmp_error(aligned)[k0:]
    err = err[np.isfinite(err)]
    tilt, slip = 0.0, 0.0
    for side in ("left", "right"):
        loaded = c[f"force_{side}"] > CONTACT_FORCE
        if np.any(loaded):
            tilt = max(tilt, float(np.max(c[f"tilt_{side}"][loaded])))
        slip = max(slip, _slip(c[f"foot_{side}_x"], c[f"foot_{side}_y"], loaded))
    margins = np.concatenate([c["cop_margin_left"], c["cop_margin_right"]])
    margins = margins[np.isfinite(margins)]
    dist = float(np.hypot(c["com_true_x"][-1] - c["com_true_x"][0], c["com_true_y"][-1] - c["com_true_y"][0]))
    return WalkMetrics(
        float(np.median(err)),
        float(np.percentile(err, 99)),
        tilt,
        slip,
        float(margins.min()) if len(margins) else np.nan,
        dist,
        *_com_errors(c, delay, k0),
    )


def _com_errors(c: dict[str, np.ndarray], delay: int, k0: int) -> tuple[float, float, float]:
    """(world, relative to the support sole, support sole's anchor) largest CoM errors [m] (WalkMetrics)."""
    if "odo_sole_x" not in c or len(c["t"]) <= delay:
        return (np.nan,) * 3
    d, n = delay, len(c["t"])
    est = slice(d + k0, n)  # row k estimates the record of row k - d
    true = slice(k0, n - d)
    left = c["odo_support_left"][est] > 0.5
    sole_true = [np.where(left, c[f"foot_left_{a}"][true], c[f"foot_right_{a}"][true]) for a in "xy"]
    com_err = [c[f"com_odo_{a}"][est] - c[f"com_true_{a}"][true] for a in "xy"]
    anchor_err = [c[f"odo_sole_{a}"][est] - sole_true[i] for i, a in enumerate("xy")]
    rel_err = [com_err[i] - anchor_err[i] for i in range(2)]
    world, rel, anchor = (float(np.nanmax(np.hypot(*e))) for e in (com_err, rel_err, anchor_err))
    return world, rel, anchor
