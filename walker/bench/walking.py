"""Cost of the whole-body walker closed in MuJoCo: real-time factor, IK time per tick, and the closed loop's wall
time against a bare ``mj_step`` loop of the same model over the same physics steps, in one run."""

from __future__ import annotations

import importlib
import time

import mujoco
import numpy as np

from walker.control import WalkingController
from walker.experiments.run import build_walker
from walker.experiments.scenario import walking
from walker.interfaces import JointCommand, SensorRecord
from walker.sim.closed_loop import LoopConfig, LoopResult, _actuator_map, run_closed_loop
from walker.sim.mujoco_model import keyframe_data, load_mujoco
from walker.sim.sensor_model import SensorModel

TITLE = "Whole-body walker in MuJoCo (paper gait, 5 cm/s, 1 s steps)"
DURATION = 10.0  # [s] simulated
PHYSICS_DT = 0.001  # [s] the walker's default (walker.experiments.scenario.SimConfig)
GOAL_RATIO = 1.5
DESCRIPTION = """\
A 10 s walk of the `nao_like` robot at the paper's gait (physics 1 ms `implicitfast`, control 10 ms, sensors 3
frames late with noise). *closed loop*: `walker.sim.run_closed_loop` with `walker.control.WalkingController`
(sensor reading, delay and noise, estimation, observer, preview control, swing feet, IK, servo-compliance
feedforward, logging, fall and divergence checks). *bare*: a plain `mj_step` loop of the same model from the same
keyframe over the same number of physics steps, replaying the closed loop's servo targets tick by tick (so the
contacts are those of the walk). *loop alone*: `run_closed_loop` again, the same sensor model and seed, with a
controller that only hands back the closed loop's recorded commands (servo targets and info row) tick by tick: the
loop's own cost (sensor reading, delay and noise, truth columns, logging, fall and divergence checks) on the same
physics, without estimation or control. All three run in this process: each repeat runs the bare loop right
before and right after the closed loop and the loop alone, and takes the mean of the two as the bare time (these
shared cores change speed over seconds; the mean cancels a steady drift). The IK time is the time inside
`WholeBodyIK.solve` per tick."""

# Where a closed-loop tick goes: (label, owner, attribute) of the functions timed in the breakdown run, in
# table order; indented labels are parts of the row above them (their time is inside it).
_STAGES: tuple[tuple[str, str, str], ...] = (
    ("physics (`mj_step`, `mj_step1` + `mj_step2`)", "mujoco", "mj_step mj_step1 mj_step2"),
    ("`WalkingController.step` (all)", "walker.control.walking_controller:WalkingController", "step"),
    ("  `StateEstimator.update`", "walker.estimation.estimator:StateEstimator", "update"),
    (
        "    floating base and CoM, compiled (`FloatingBaseEstimator.update`)",
        "walker.estimation.base:FloatingBaseEstimator",
        "update",
    ),
    ("  the support soles' anchors (`Pattern.soles`)", "walker.control.pattern:Pattern", "soles"),
    ("  observer correction (`LipmWalker.correct`)", "walker.control.lipm_walker:LipmWalker", "correct"),
    (
        "  strategy, reference window, preview law, observer advance (`LipmWalker.plan_frame`)",
        "walker.control.lipm_walker:LipmWalker",
        "plan_frame",
    ),
    ("    reference window and feet terms (`Pattern.window`)", "walker.control.pattern:Pattern", "window"),
    ("    preview law (`PreviewLaw.control`)", "walker.control.preview_law:PreviewLaw", "control"),
    ("  body targets, IK, servo targets (`WholeBody.command`)", "walker.control.whole_body:WholeBody", "command"),
    ("    `WholeBodyIK.solve`", "walker.kinematics.ik:WholeBodyIK", "solve"),
    ("    servo targets (`ServoTargets.targets`)", "walker.control.servo_targets:ServoTargets", "targets"),
    ("  log row (`Recorder.row`)", "walker.control.recorder:Recorder", "row"),
    ("`MujocoSensors.read` + `truth_values`", "walker.sim.mujoco_sensors:MujocoSensors", "read truth_values"),
    ("`DelayedNoisySensors.push`", "walker.sim.sensor_model:DelayedNoisySensors", "push"),
    (
        "`DivergenceMonitor.check` + `FallDetector.check` (once per tick)",
        "walker.sim.monitors:DivergenceMonitor",
        "check",
    ),
    ("", "walker.sim.monitors:FallDetector", "check"),
    ("loop's log row (`_Recorder.add`)", "walker.sim.closed_loop:_Recorder", "add"),
)


class _StageTimer:
    """Wraps the functions of ``_STAGES`` with wall-clock timers for one run (about 0.3 us per call added)."""

    def __init__(self) -> None:
        self.seconds: dict[tuple[str, str], float] = {}
        self._saved: list[tuple[object, str, object]] = []

    def __enter__(self) -> _StageTimer:
        for _label, owner, attrs in _STAGES:
            module, _, cls = owner.partition(":")
            target = importlib.import_module(module)
            if cls:
                target = getattr(target, cls)
            for attr in attrs.split():
                self._wrap(target, owner, attr)
        return self

    def _wrap(self, target: object, owner: str, attr: str) -> None:
        fn = getattr(target, attr)
        key = (owner, attr)
        seconds = self.seconds
        seconds[key] = 0.0
        clock = time.perf_counter

        def timed(*args, **kwargs):
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                seconds[key] += clock() - t0

        self._saved.append((target, attr, fn))
        setattr(target, attr, timed)

    def __exit__(self, *exc: object) -> None:
        for target, attr, fn in reversed(self._saved):
            setattr(target, attr, fn)

    def rows(self, ticks: int, wall: float) -> list[str]:
        rows, merged = [], 0.0
        totals: list[tuple[str, float]] = []
        for label, owner, attrs in _STAGES:
            total = sum(self.seconds[(owner, a)] for a in attrs.split())
            if not label and totals:  # continues the row above
                totals[-1] = (totals[-1][0], totals[-1][1] + total)
            else:
                totals.append((label, total))
        top = 0.0
        for label, total in totals:
            rows.append(f"| {label} | {1e6 * total / ticks:.0f} |")
            if not label.startswith(" "):
                top += total
        merged = wall - top
        rows.append(
            f"| rest of the loop (substeps, ctrl ramp, log row building, pushes) | {1e6 * merged / ticks:.0f} |"
        )
        rows.append(f"| **closed loop (this run)** | {1e6 * wall / ticks:.0f} |")
        return rows


class _Recording:
    """Records the commands the controller sends (for the replays) and the time spent in the IK."""

    def __init__(self, controller: WalkingController) -> None:
        self.controller = controller
        self.targets: list[np.ndarray] = []
        self.infos: list[dict[str, float]] = []
        self.ik_seconds: list[float] = []
        ik = controller.body.ik
        solve = ik.solve

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            out = solve(*args, **kwargs)
            self.ik_seconds.append(time.perf_counter() - t0)
            return out

        ik.solve = timed  # type: ignore[method-assign]

    def step(self, record: SensorRecord) -> JointCommand:
        cmd = self.controller.step(record)
        self.targets.append(cmd.q_target.copy())
        self.infos.append(dict(cmd.info))
        return cmd


class _Replay:
    """A controller that ignores its sensor records and hands back a recorded run's commands, in order."""

    def __init__(self, joint_names: tuple[str, ...], targets: list[np.ndarray], infos: list[dict[str, float]]) -> None:
        self.commands = iter([JointCommand(joint_names, q, info) for q, info in zip(targets, infos, strict=True)])

    def step(self, record: SensorRecord) -> JointCommand:
        return next(self.commands)


def _timed_run(controller: _Recording | _Replay, cfg: LoopConfig) -> tuple[LoopResult, float]:
    """:func:`run_closed_loop` of ``controller`` from the stand keyframe (Nao sensor model, seed 0), and its wall
    time [s]."""
    model = load_mujoco("nao_like")
    data = keyframe_data(model)
    t0 = time.perf_counter()
    res = run_closed_loop(model, data, controller, config=cfg, sensor_model=SensorModel(), seed=0)
    return res, time.perf_counter() - t0


def _closed_loop():
    """The closed loop with the walker's default settings."""
    rec = _Recording(build_walker(walking(DURATION, speed_x=0.05, step_duration=1.0))[3])
    cfg = LoopConfig(physics_dt=PHYSICS_DT, duration=DURATION)
    res, wall = _timed_run(rec, cfg)
    return res, rec, wall, cfg


def _loop_alone(rec: _Recording, cfg: LoopConfig) -> tuple[float, np.ndarray]:
    """Wall time of :func:`run_closed_loop` replaying ``rec``'s commands, and the replay's true CoM x (to check
    that it ran the same physics)."""
    res, wall = _timed_run(_Replay(rec.controller.body.joint_names, rec.targets, rec.infos), cfg)
    return wall, res.columns["com_true_x"]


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


REPEATS = 9  # repeats of (bare, closed loop, loop alone, bare) in this process; the table gives the repeat with the
# median ratio


def run() -> str:
    repeats = []
    # A first closed loop pays the first calls' costs (caches, lazy set-up) and gives the servo targets the bare
    # loops replay (every closed loop of the same walk sends the same ones).
    _, first, _, cfg = _closed_loop()
    for _ in range(REPEATS):
        # the bare loop right before and right after the closed loop and its replay: their mean cancels a drift
        # of the machine's speed over the repeat (these shared cores change speed over seconds)
        bare_before, steps = _bare(first.targets, cfg.substeps, first.controller.body.joint_names)
        res, rec, wall, cfg = _closed_loop()
        alone_wall, replayed_com = _loop_alone(rec, cfg)
        if not np.array_equal(replayed_com, res.columns["com_true_x"]):
            raise RuntimeError("the loop-alone replay did not run the closed loop's physics (true CoM differs)")
        bare_after, steps = _bare(rec.targets, cfg.substeps, rec.controller.body.joint_names)
        bare_wall = 0.5 * (bare_before + bare_after)
        repeats.append((wall / bare_wall, wall, bare_wall, alone_wall, rec, res))
    ratio, wall, bare_wall, alone_wall, rec, res = sorted(repeats, key=lambda p: p[0])[REPEATS // 2]
    ticks = len(rec.targets)
    alone, controller = alone_wall / bare_wall, (wall - alone_wall) / bare_wall
    ik_us = 1e6 * np.array(rec.ik_seconds)
    with _StageTimer() as stages:
        _, _, staged_wall, _ = _closed_loop()
    goal = "met" if ratio <= GOAL_RATIO else "NOT met"
    return "\n".join(
        [
            DESCRIPTION,
            "",
            f"{REPEATS} repeats (bare, closed loop, loop alone, bare; the bare time is the mean of the two) in this "
            f"run; the rows are the repeat with the median ratio, the ratios of all repeats in run order: "
            f"{', '.join(f'{p[0]:.2f}' for p in repeats)}.",
            "",
            "| quantity | value |",
            "|---|---|",
            f"| status | {res.status} {res.reason} |",
            f"| physics steps | {steps} ({ticks} control ticks) |",
            f"| closed loop wall time | {wall:.2f} s (real-time factor {res.t_end / wall:.1f}) |",
            f"| bare `mj_step` loop wall time | {bare_wall:.3f} s (real-time factor {res.t_end / bare_wall:.1f}, "
            f"{1e6 * bare_wall / steps:.0f} us per step) |",
            f"| ratio closed loop / bare | **{ratio:.2f}** (goal <= {GOAL_RATIO:g}: **{goal}**) |",
            f"| loop alone (replayed commands) wall time | {alone_wall:.3f} s, {alone:.2f} x bare |",
            f"| the ratio in parts: physics + loop + controller | 1 + {alone - 1:.2f} + {controller:.2f} (the "
            f"controller's part is (closed loop - loop alone) / bare) |",
            f"| IK per tick | median {np.median(ik_us):.0f} us, p99 {np.percentile(ik_us, 99):.0f} us |",
            f"| controller and loop per tick (closed loop - bare) | {1e6 * (wall - bare_wall) / ticks:.0f} us, of "
            f"which the controller (closed loop - loop alone) {1e6 * (wall - alone_wall) / ticks:.0f} us |",
            "",
            f"The goal leaves the loop and the controller together {GOAL_RATIO - 1:g} x bare = "
            f"{1e6 * (GOAL_RATIO - 1) * bare_wall / ticks:.0f} us per tick; the loop alone takes "
            f"{1e6 * (alone_wall - bare_wall) / ticks:.0f} us of it.",
            "",
            "Where the closed loop's time goes: a second run with wall-clock timers around the functions below "
            "(each timer adds about 0.3 us per call, so this run is a little slower); time per control tick, "
            "indented rows are inside the row above:",
            "",
            "| stage | us per tick |",
            "|---|---|",
            *stages.rows(ticks, staged_wall),
        ]
    )
