"""Cost of the whole-body walker closed in MuJoCo: real-time factor, IK time per tick, and the closed loop's wall
time against a bare ``mj_step`` loop of the same model over the same physics steps, in one run."""

from __future__ import annotations

import cProfile
import pstats
import time

import mujoco
import numpy as np

from walker.bench.walk_loop import plan_walk
from walker.control import WalkingController
from walker.gait import WalkCommand
from walker.interfaces import JointCommand, SensorRecord
from walker.sim.closed_loop import LoopConfig, _actuator_map, run_closed_loop
from walker.sim.mujoco_model import keyframe_data, load_mujoco
from walker.sim.sensor_model import SensorModel

TITLE = "Whole-body walker in MuJoCo (paper gait, 5 cm/s, 1 s steps)"
DURATION = 10.0  # [s] simulated
PHYSICS_DT = 0.002  # [s]
GOAL_RATIO = 1.5
DESCRIPTION = """\
A 10 s walk of the `nao_like` robot at the paper's gait (physics 2 ms `implicitfast`, control 10 ms, sensors 3
frames late with noise). *closed loop*: `walker.sim.run_closed_loop` with `walker.control.WalkingController`
(sensor reading, delay and noise, estimation, observer, preview control, swing feet, IK, servo-compliance
feedforward, logging, fall and divergence checks). *bare*: a plain `mj_step` loop of the same model from the same
keyframe over the same number of physics steps, replaying the closed loop's servo targets tick by tick (so the
contacts are those of the walk). Both run in this process, one after the other; the IK time is the time inside
`WholeBodyIK.solve` per tick."""

_STAGES = (
    ("mj_step1 + mj_step2 (physics)", ("mj_step1", "mj_step2")),
    ("WalkingController.step (all)", ("walking_controller.py:step",)),
    ("  StateEstimator.update", ("estimator.py:update",)),
    ("  WholeBodyIK.solve", ("ik.py:solve",)),
    ("  ComplianceFeedforward.torques", ("compliance.py:torques",)),
    ("  PreviewController.step", ("preview.py:step",)),
    ("MujocoSensors.read + truth", ("mujoco_sensors.py:read", "mujoco_sensors.py:truth")),
    ("DelayedNoisySensors.push", ("sensor_model.py:push",)),
)


class _Recording:
    """Records the targets the controller sends (for the bare replay) and the time spent in the IK."""

    def __init__(self, controller: WalkingController) -> None:
        self.controller = controller
        self.targets: list[np.ndarray] = []
        self.ik_seconds: list[float] = []
        solve = controller.ik.solve

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            out = solve(*args, **kwargs)
            self.ik_seconds.append(time.perf_counter() - t0)
            return out

        controller.ik.solve = timed  # type: ignore[method-assign]

    def step(self, record: SensorRecord) -> JointCommand:
        cmd = self.controller.step(record)
        self.targets.append(cmd.q_target.copy())
        return cmd


def _closed_loop(profile: cProfile.Profile | None = None):
    setup, plan = plan_walk(WalkCommand(speed_x=0.05, step_duration=1.0), DURATION)
    model = load_mujoco("nao_like")
    data = keyframe_data(model)
    rec = _Recording(WalkingController(setup, plan))
    cfg = LoopConfig(physics_dt=PHYSICS_DT, duration=DURATION)
    t0 = time.perf_counter()
    if profile is not None:
        profile.enable()
    res = run_closed_loop(model, data, rec, config=cfg, sensor_model=SensorModel(), seed=0)
    if profile is not None:
        profile.disable()
    wall = time.perf_counter() - t0
    return res, rec, wall, cfg


def _bare(targets: list[np.ndarray], substeps: int, joint_names: tuple[str, ...]) -> tuple[float, int]:
    model = load_mujoco("nao_like")
    model.opt.timestep = PHYSICS_DT
    data = keyframe_data(model)
    act, idx = _actuator_map(model, joint_names)
    n = 0
    t0 = time.perf_counter()
    for q in targets:
        data.ctrl[act] = q[idx]
        for _ in range(substeps):
            mujoco.mj_step(model, data)
            n += 1
    return time.perf_counter() - t0, n


def _profile_rows(prof: cProfile.Profile, ticks: int) -> list[str]:
    st = pstats.Stats(prof)
    cum: dict[str, float] = {}
    for (file, _line, func), (_cc, _nc, _tt, ct, _callers) in st.stats.items():  # type: ignore[attr-defined]
        key = f"{file.rsplit('/', 1)[-1]}:{func}" if file != "~" else func.split(".")[-1].rstrip(">}")
        cum[key] = cum.get(key, 0.0) + ct
    rows = []
    for label, keys in _STAGES:
        total = sum(v for k, v in cum.items() if k in keys)
        rows.append(f"| {label} | {1e6 * total / ticks:.0f} |")
    return rows


def run() -> str:
    res, rec, wall, cfg = _closed_loop()
    ticks = len(rec.targets)
    bare_wall, steps = _bare(rec.targets, cfg.substeps, rec.controller.joint_names)
    ratio = wall / bare_wall
    ik_us = 1e6 * np.array(rec.ik_seconds)
    prof = cProfile.Profile()
    _closed_loop(prof)
    goal = "met" if ratio <= GOAL_RATIO else "NOT met"
    return "\n".join(
        [
            DESCRIPTION,
            "",
            "| quantity | value |",
            "|---|---|",
            f"| status | {res.status} {res.reason} |",
            f"| physics steps | {steps} ({ticks} control ticks) |",
            f"| closed loop wall time | {wall:.2f} s (real-time factor {res.t_end / wall:.1f}) |",
            f"| bare `mj_step` loop wall time | {bare_wall:.3f} s (real-time factor {res.t_end / bare_wall:.1f}, "
            f"{1e6 * bare_wall / steps:.0f} us per step) |",
            f"| ratio closed loop / bare | **{ratio:.1f}** (goal <= {GOAL_RATIO:g}: **{goal}**) |",
            f"| IK per tick | median {np.median(ik_us):.0f} us, p99 {np.percentile(ik_us, 99):.0f} us |",
            f"| controller tick (closed loop minus bare, per tick) | {1e6 * (wall - bare_wall) / ticks:.0f} us |",
            "",
            "Where the closed loop's time goes (a second run under `cProfile`, which inflates Python-heavy stages; "
            "cumulative time per control tick):",
            "",
            "| stage | us per tick |",
            "|---|---|",
            *_profile_rows(prof, ticks),
        ]
    )
