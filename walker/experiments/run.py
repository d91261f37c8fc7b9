"""The one run driver: plan, strategy, walker, plant (MuJoCo or the kinematic plant), push, log, metrics.

:func:`run_scenario` is what the command line, sweeps, the bench, the tests and the studies run. It never raises
for what happens *in* the run: a fall or a divergence ends it with that status. It raises
:class:`~walker.errors.ConfigError` / :class:`~walker.errors.ModelError` only for bad input, before the run starts.

The robot (``sim.model``) enters through its description only: the controller's setup from
:func:`walker.robots.load_robot`, the simulated robot from :func:`walker.sim.robot_model.build_mujoco`, its fall
criteria and "stabilized" levels from its derived settings.

Plants (``sim.plant``): ``"mujoco"``, the robot's MuJoCo model (:func:`walker.sim.run_closed_loop`), with the
scenario's sensor delay and noise and its push (the outcome's ``sensing`` says what the readings were made of);
``"kinematic"``, the plant without MuJoCo (:class:`walker.plant.KinematicPlant`: ideal servos, a rigid robot,
cart-table ZMP; no pushes), the scenario's sensor model applied to its records; or ``"lipm"``, the walker's LIPM
half (observer, strategy, pattern law) on the 3D-LIPM with the support's ZMP limits (:mod:`walker.plant.lipm`),
with the scenario's push and the sensor delay ``sensors.delay_frames``. ``truth=True`` adds MuJoCo's truth
columns (:class:`walker.sim.truth.TruthProbe`) for the walking metrics that need them.
"""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from walker.balance.registry import STRATEGIES, StrategyContext, build_strategy, strategy_events
from walker.errors import ConfigError
from walker.experiments.metrics import align_measurements, push_metrics, walk_metrics
from walker.experiments.scenario import Scenario, robot_setup
from walker.logs import write_log
from walker.provenance import provenance


@dataclass
class RunOutcome:
    scenario: Scenario
    status: str  # "completed" (walked to the end, never pushed), "recovered" (pushed and walked on), "fell", "diverged"
    reason: str
    t_end: float  # [s]
    push_time: float | None  # [s] start of the push, None without one
    columns: dict[str, np.ndarray]
    metrics: dict[str, float]
    events: list[dict[str, Any]] = field(default_factory=list)  # what the balance strategy did, per footstep
    plan: Any = None  # the footstep plan at the end of the run (with every modification)
    # what the controller's readings were made of (MuJoCo plant: walker.sim.mujoco_sensors.sensing), e.g. contact
    # forces standing in for the foot force sensors a robot lacks
    sensing: dict[str, str] = field(default_factory=dict)

    @property
    def fell(self) -> bool:
        return self.status == "fell"

    @property
    def diverged(self) -> bool:
        return self.status == "diverged"

    def metadata(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario.to_table(),
            "seed": self.scenario.seed,
            "status": self.status,
            "reason": self.reason,
            "push_time": self.push_time,
            "metrics": self.metrics,
            "balance_events": self.events,
            "sensing": self.sensing,
            "provenance": provenance(),
            "notes": "measured columns (zmp_x/y, com_x/y/z, com_odo_x/y) are aligned to t: the sensor delay is undone",
        }

    def write(self, path: str | Path) -> Path:
        return write_log(path, self.columns, self.metadata())


def push_start(scenario: Scenario, plan: Any) -> float:
    """[s] when the push starts: ``push.at``, or the first ``push.phase`` at ``push.progress`` from then on."""
    p = scenario.push
    if not p.phase:
        return p.at
    for step in plan.steps[1:]:
        if p.phase == "double":
            t0, t1 = step.t_begin, step.t_single
        else:
            if step.side != p.phase.split("_")[0]:
                continue
            t0, t1 = step.t_single, step.t_end
        if t1 <= t0:
            continue
        t = t0 + p.progress * (t1 - t0)
        if t >= p.at - 1e-9:
            return t
    raise ConfigError(
        f"push.phase = {p.phase!r} at progress {p.progress} does not occur after push.at = {p.at} s "
        f"in this gait (plan ends at {plan.t_final:g} s)"
    )


def build_walker(scenario: Scenario) -> tuple[Any, Any, Any, Any]:
    """The robot setup, the plan, the balance strategy and the walker of ``scenario`` (no plant): the whole-body
    :class:`walker.control.WalkingController`, or for the LIPM plant its LIPM half,
    :class:`walker.control.lipm_walker.LipmWalker`."""
    from walker.control import WalkingController
    from walker.control.lipm_walker import LipmWalker
    from walker.lipm import LipmParams

    setup = robot_setup(scenario.sim.model)
    soles = setup.sole_positions()
    plan = scenario.plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    w = scenario.walker
    lipm = LipmParams(dt=w.control_dt, com_height=w.com_height, gravity=w.gravity)
    context = StrategyContext(lipm=lipm, speed=(scenario.gait.speed_x, scenario.gait.speed_y), sole=setup.sole())
    strategy = build_strategy(scenario.balance, context)
    if STRATEGIES[scenario.balance.strategy].whole_body_lipm or scenario.sim.plant == "lipm":
        # the MPC plans the whole robot as one LIPM (the walker's feet-as-point-masses split is a model of the
        # preview controller's body only); the LIPM plant is one point mass
        w = dataclasses.replace(w, foot_mass=0.0)
    if scenario.sim.plant == "lipm":
        return setup, plan, strategy, LipmWalker(plan, w, setup.kinematics.mass, setup.com(), strategy)
    return setup, plan, strategy, WalkingController(setup, plan, w, balance=strategy)


def run_scenario(
    scenario: Scenario,
    *,
    truth: bool = False,
    progress: bool = False,
    video: str | Path | None = None,
    instrument: Any = None,
) -> RunOutcome:
    """Simulate ``scenario`` and return its log and metrics (module docstring).

    ``instrument(controller)``, if given, returns the object whose ``step(record)`` the loop calls instead of the
    controller's (e.g. :class:`walker.experiments.baselines.TickTimer`); it must delegate.
    """
    setup, plan, strategy, controller = build_walker(scenario)
    push_t = None
    if scenario.push.force > 0:
        if scenario.sim.plant == "kinematic":
            raise ConfigError(f"push.force = {scenario.push.force} N: sim.plant = 'kinematic' takes no push")
        push_t = push_start(scenario, plan)
        if push_t >= scenario.duration:
            raise ConfigError(
                f"the push would start at {push_t:.3f} s, after the end of the run (duration = {scenario.duration} s)"
            )
        if push_t + scenario.push.duration > scenario.duration + 1e-9:
            raise ConfigError(
                f"the push outlasts the run: it would start at {push_t:.3f} s and end at "
                f"{push_t + scenario.push.duration:.3f} s, after duration = {scenario.duration:g} s"
            )
    stepper = controller if instrument is None else instrument(controller)
    bar = _progress(round(scenario.duration / scenario.walker.control_dt), scenario.name) if progress else None
    sensing: dict[str, str] = {}
    try:
        if scenario.sim.plant == "mujoco":
            status, reason, t_end, columns, sensing = _run_mujoco(scenario, setup, stepper, push_t, truth, bar, video)
        elif scenario.sim.plant == "kinematic":
            status, reason, t_end, columns = _run_kinematic(scenario, setup, stepper, bar)
        else:
            status, reason, t_end, columns = _run_lipm(scenario, setup, stepper, plan, push_t, bar)
    finally:
        if bar is not None:
            bar.close()
    align_measurements(columns, int(scenario.walker.sensor_delay_frames))
    if status == "ok":
        status = "completed" if push_t is None else "recovered"
    metrics = summary_metrics(columns, scenario, status, t_end, push_t)
    return RunOutcome(
        scenario=scenario,
        status=status,
        reason=reason,
        t_end=t_end,
        push_time=push_t,
        columns=columns,
        metrics=metrics,
        events=strategy_events(strategy),
        plan=controller.plan,
        sensing=sensing,
    )


def _run_mujoco(
    scenario: Scenario, setup: Any, stepper: Any, push_t: float | None, truth: bool, bar: Any, video: Any
) -> tuple[str, str, float, dict[str, np.ndarray], dict[str, str]]:
    from walker.sim.closed_loop import LoopConfig, run_closed_loop
    from walker.sim.monitors import FallCriteria
    from walker.sim.mujoco_model import use_dc_motor_servos
    from walker.sim.push import Push
    from walker.sim.robot_model import build_mujoco
    from walker.sim.truth import TruthProbe

    pushes: tuple[Push, ...] = ()
    if push_t is not None:
        pc = scenario.push
        pushes = (Push(pc.force, pc.direction, pc.duration, push_t, body=pc.body, point=pc.point),)
    robot = scenario.robot()
    mj = build_mujoco(robot.description)
    model = mj.model
    if scenario.sim.servo == "dc_motor":
        use_dc_motor_servos(model)
    data = mj.stand_data()
    if truth:
        stepper = TruthProbe(stepper, model, data, setup.sole_boxes(), sensor_map=mj.sensor_map)
    loop = LoopConfig(
        physics_dt=scenario.sim.physics_dt, control_dt=scenario.walker.control_dt, duration=scenario.duration
    )
    recorder = None
    if video is not None:
        from walker.sim.video import VideoRecorder

        recorder = VideoRecorder(model, video)
    try:
        result = run_closed_loop(
            model,
            data,
            stepper,
            config=loop,
            sensor_model=scenario.sensors,
            seed=scenario.seed,
            pushes=pushes,
            progress=(lambda _tick: bar.update(1)) if bar is not None else None,
            on_tick=recorder.capture if recorder is not None else None,
            fall=FallCriteria(**robot.extras.fall_criteria()),
            sensor_map=mj.sensor_map,
        )
    finally:
        if recorder is not None:
            recorder.close()
    return result.status, result.reason, result.t_end, result.columns, result.sensing


def _run_kinematic(
    scenario: Scenario, setup: Any, stepper: Any, bar: Any
) -> tuple[str, str, float, dict[str, np.ndarray]]:
    from walker.plant import KinematicPlant, run_kinematic
    from walker.sim.sensor_model import DelayedNoisySensors

    lags = setup.servo_lags() if scenario.sim.servo_lag else None
    plant = KinematicPlant(
        setup, scenario.walker.control_dt, gravity=scenario.walker.gravity, servo_time_constants=lags
    )
    sensors = DelayedNoisySensors(scenario.sensors, scenario.seed).push
    columns = run_kinematic(stepper, plant, scenario.duration, sensors=sensors, progress=bar)
    t_end = float(columns["t"][-1]) + scenario.walker.control_dt if len(columns.get("t", ())) else 0.0
    return "ok", "", t_end, columns


def _run_lipm(
    scenario: Scenario, setup: Any, walker: Any, plan: Any, push_t: float | None, bar: Any
) -> tuple[str, str, float, dict[str, np.ndarray]]:
    from walker.gait import phase_at
    from walker.plant import LipmPlant, LipmPlantConfig

    w, dt = scenario.walker, scenario.walker.control_dt
    config = LipmPlantConfig(
        w.com_height, w.gravity, dt, setup.kinematics.mass, setup.sole(margin=0.0), scenario.sensors.delay_frames
    )
    plant = LipmPlant(config, setup.com())
    pc = scenario.push
    direction = np.radians(pc.direction)
    force = pc.force * np.array([np.cos(direction), np.sin(direction)])
    rows: list[dict[str, float]] = []
    status, reason = "ok", ""
    for k in range(round(scenario.duration / dt)):
        t = k * dt
        measured = plant.measurement()
        com, zmp = measured.com, measured.zmp
        correction = walker.correct(com, zmp, measured.t)
        tick = walker.plan_frame(correction, measured)
        impulse = None
        if push_t is not None:
            overlap = min(t + dt, push_t + pc.duration) - max(t, push_t)
            impulse = force * overlap if overlap > 0.0 else None
        ph = phase_at(walker.pattern.plan, t)
        rows.append(
            {
                "t": t,
                "com_true_x": float(plant.c[0]),
                "com_true_y": float(plant.c[1]),
                "zmp_true_x": float(plant.p[0]),
                "zmp_true_y": float(plant.p[1]),
                "zmp_x": float(zmp[0]),
                "zmp_y": float(zmp[1]),
                "com_x": float(com[0]),
                "com_y": float(com[1]),
                "zmp_ref_x": float(tick.reference[0]),
                "zmp_ref_y": float(tick.reference[1]),
                "com_ref_x": float(walker.x_hat[0, 0]),
                "com_ref_y": float(walker.x_hat[0, 1]),
                "obs_zmp_x": float(tick.x_next[2, 0]),
                "obs_zmp_y": float(tick.x_next[2, 1]),
                "e_com_x": float(correction.e[0, 0]),
                "e_com_y": float(correction.e[0, 1]),
                "step_index": float(ph.index),
                "step_mod_x": float(walker.step_shift[0]),
                "step_mod_y": float(walker.step_shift[1]),
                "push_fx": float(force[0]) if impulse is not None else 0.0,
                "push_fy": float(force[1]) if impulse is not None else 0.0,
                "zmp_clipped": float(plant.clipped),
            }
        )
        plant.step(tick.x_next[2], walker.pattern.plan, t, impulse)
        if bar is not None:
            bar.update(1)
        if plant.fallen:
            status, reason = (
                "fell",
                f"the CoM is more than {config.fall_distance:g} m from the ZMP at t = {t + dt:.3f} s",
            )
            break
    columns = {key: np.array([r[key] for r in rows]) for key in rows[0]}
    return status, reason, len(rows) * dt, columns


def summary_metrics(
    columns: dict[str, np.ndarray], scenario: Scenario, status: str, t_end: float, push_t: float | None
) -> dict[str, float]:
    fell = status == "fell"
    m: dict[str, float] = {"fell": fell, "diverged": status == "diverged", "duration_s": float(t_end)}
    if len(columns.get("t", ())) < 2:
        return m
    m.update(walk_metrics(columns))
    if (
        scenario.sim.plant != "mujoco"
    ):  # the plant's own ZMP (cart-table, or the LIPM's realised ZMP) against the reference
        err = np.hypot(columns["zmp_true_x"] - columns["zmp_ref_x"], columns["zmp_true_y"] - columns["zmp_ref_y"])
        err = err[np.isfinite(err)]
        m["plant_median_zmp_error_m"] = float(np.median(err)) if err.size else float("nan")
        m["plant_max_zmp_error_m"] = float(err.max()) if err.size else float("nan")
        for key in ("tipping", "zmp_clipped"):
            if key in columns:
                m[f"{key}_ticks"] = int(columns[key][-1])
    if push_t is not None:
        from walker.experiments.metrics import StabilityCriteria
        from walker.robots.derive import stability_levels

        reference = StabilityCriteria()
        levels = stability_levels(
            scenario.robot().extras.geometry,
            {"zmp_error": reference.zmp_error, "com_velocity_error": reference.com_velocity_error},
        )
        criteria = StabilityCriteria(zmp_error=levels["zmp_error"], com_velocity_error=levels["com_velocity_error"])
        pm = push_metrics(
            columns, fell=fell or status == "diverged", impulse_Ns=scenario.push.impulse, criteria=criteria
        )
        m.update({k: v for k, v in pm.items() if k not in ("fell",)})
    return {k: (float(v) if isinstance(v, float | np.floating) else v) for k, v in m.items()}


def _progress(total: int, name: str) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc=name, unit="tick", disable=not sys.stderr.isatty(), leave=False)
