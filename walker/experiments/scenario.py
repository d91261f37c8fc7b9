"""Scenarios: everything one run needs, as a tree of validated frozen dataclasses, loadable from TOML.

```toml
[scenario]
name = "paper-push"
description = "..."
duration = 8.0       # [s]
seed = 0

[gait]               # walker.gait.WalkCommand fields (+ standing_time)
speed_x = 0.05
step_duration = 1.0

[push]               # force 0 = no push
force = 1000.0       # [N]
direction = 90.0     # [deg], 0 = forward, 90 = left
duration = 0.01      # [s]
at = 2.0             # [s] push time, or the earliest time for `phase`
phase = ""           # "", "left_single", "right_single" or "double": start at `progress` into that phase
progress = 0.4       # [-] 0..1 into the phase

[balance]            # strategy, and a table per strategy (walker.balance.registry)
strategy = "lunge"
[balance.lunge]
threshold = 0.004

[walker]             # walker.control.WalkerConfig fields
[sensors]            # walker.sim.sensor_model.SensorModel fields
[sim]                # the robot, the plant, physics step, servo model
model = "nao_like"   # a shipped robot (models/NAME/robot.toml) or the path of a robot description
```

Every table is optional (defaults are the paper's experiment on nao_like) and unknown keys are rejected with the
valid ones. Sweeps and the command line change any leaf by its dotted name (``push.force``, ``balance.strategy``).
The robot sets the defaults of its gait, of the walker settings derived from it, of the physics step and of the
pushed body; they follow a change of ``sim.model`` (:mod:`walker.experiments.robot_params`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from walker.balance.registry import BalanceConfig
from walker.config import flatten, from_dict, override, parameter_names, read_toml, to_dict
from walker.control.config import WalkerConfig
from walker.control.robot_setup import RobotSetup
from walker.errors import ConfigError, check_choice, check_range, check_seed
from walker.experiments.robot_params import follow_robot, with_robot_defaults
from walker.sim.sensor_model import SensorModel

PHASES = ("", "left_single", "right_single", "double")
PLANTS = ("mujoco", "kinematic", "lipm")


@dataclass(frozen=True)
class GaitConfig:
    """The walking command (see :class:`walker.gait.WalkCommand`, which validates the speeds against limits)."""

    speed_x: float = 0.05  # [m/s]
    speed_y: float = 0.0  # [m/s]
    turn_rate: float = 0.0  # [rad/s]
    step_duration: float = 1.0  # [s]
    double_support: float = 0.2  # [-] share of each step on both feet
    step_width: float = 0.10  # [m]
    standing_time: float = 0.5  # [s] standing still before the first weight transfer
    stop_at_end: bool = True  # the walk ends standing within the run; False: it walks on past the end
    # [s, m/s, m/s, rad/s] (t, speed_x, speed_y, turn_rate) rows: the speeds change at each t (the first row's at
    # the start); empty: speed_x, speed_y and turn_rate throughout
    schedule: tuple[tuple[float, float, float, float], ...] = ()

    def __post_init__(self) -> None:
        check_range("gait.standing_time", self.standing_time, 0.0, 10.0, lo_open=True, unit="s")
        times = [row[0] for row in self.schedule]
        if any(len(row) != 4 for row in self.schedule) or times != sorted(set(times)) or (times and times[0] != 0.0):
            raise ConfigError(
                f"gait.schedule = {[list(r) for r in self.schedule]} must be rows (t, speed_x, speed_y, turn_rate) "
                "with increasing t from 0 s"
            )

    def command(self, limits: Any = None) -> Any:
        """The walking command, or the schedule [(t, command), ...] of ``schedule``, validated against ``limits`` (a
        :class:`walker.gait.WalkLimits`; default the Nao-scale limits)."""
        from walker.gait import NAO_LIMITS, WalkCommand

        if self.schedule:
            return [
                (t, replace(self, schedule=(), speed_x=vx, speed_y=vy, turn_rate=w).command(limits))
                for t, vx, vy, w in self.schedule
            ]
        return WalkCommand(
            limits=NAO_LIMITS if limits is None else limits,
            speed_x=self.speed_x,
            speed_y=self.speed_y,
            turn_rate=self.turn_rate,
            step_duration=self.step_duration,
            double_support=self.double_support,
            step_width=self.step_width,
        )


@dataclass(frozen=True)
class PushConfig:
    """A horizontal push (:class:`walker.sim.push.Push`); ``force = 0`` means no push."""

    force: float = 0.0  # [N]
    direction: float = 90.0  # [deg] 0 = forward, 90 = left
    duration: float = 0.01  # [s]
    at: float = 2.0  # [s] start time, or the earliest start when a phase is given
    phase: str = ""  # "" (use `at`), "left_single", "right_single", "double"
    progress: float = 0.4  # [-] how far into the phase the push starts
    body: str = "torso"
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m] in the body frame

    def __post_init__(self) -> None:
        check_range("push.force", self.force, 0.0, 1e5, unit="N")
        check_range("push.direction", self.direction, -360.0, 360.0, unit="deg")
        check_range("push.duration", self.duration, 0.0, 10.0, lo_open=True, unit="s")
        check_range("push.at", self.at, 0.0, 3600.0, unit="s")
        check_choice("push.phase", self.phase, PHASES)
        check_range("push.progress", self.progress, 0.0, 1.0, hi_open=True)
        if not isinstance(self.body, str) or not self.body:
            raise ConfigError(f"push.body must be a body name, got {self.body!r}")

    @property
    def impulse(self) -> float:
        """[N s]"""
        return self.force * self.duration


@dataclass(frozen=True)
class SimConfig:
    physics_dt: float = 0.001  # [s] MuJoCo step (implicitfast; why 1 ms: docs/walking.md)
    servo: str = "pd"  # "pd" (stall-torque clipped PD) or "dc_motor" (torque falls with speed)
    model: str = "nao_like"  # the robot: a shipped name (models/NAME/robot.toml) or a robot description's path
    plant: str = "mujoco"  # "mujoco"; "kinematic": walker.plant.KinematicPlant (no MuJoCo, no pushes); "lipm":
    # the walker's LIPM half on a 3D-LIPM plant with the support's ZMP limits (walker.plant.lipm)
    servo_lag: bool = False  # kinematic plant: joints follow first-order servos with the robot's lags kv / kp

    def __post_init__(self) -> None:
        check_range("sim.physics_dt", self.physics_dt, 0.0005, 0.005, unit="s")
        check_choice("sim.servo", self.servo, ("pd", "dc_motor"))
        check_choice("sim.plant", self.plant, PLANTS)
        if not isinstance(self.servo_lag, bool):
            raise ConfigError(f"sim.servo_lag = {self.servo_lag!r} must be true or false")
        from walker.robots import robot_path

        robot_path(self.model, "sim.model")


@dataclass(frozen=True)
class Scenario:
    name: str = "custom"
    description: str = ""
    duration: float = 8.0  # [s]
    seed: int = 0
    gait: GaitConfig = field(default_factory=GaitConfig)
    push: PushConfig = field(default_factory=PushConfig)
    balance: BalanceConfig = field(default_factory=BalanceConfig)
    walker: WalkerConfig = field(default_factory=WalkerConfig)
    sensors: SensorModel = field(default_factory=SensorModel)
    sim: SimConfig = field(default_factory=SimConfig)

    def __post_init__(self) -> None:
        check_range("duration", self.duration, 0.0, 3600.0, lo_open=True, unit="s")
        check_seed("seed", self.seed)
        if self.push.force > 0 and self.push.at >= self.duration:
            raise ConfigError(
                f"push.at = {self.push.at} s is after the end of the run (duration = "
                f"{self.duration} s); valid range is [0, {self.duration})"
            )
        if self.push.force > 0 and self.push.at + self.push.duration > self.duration + 1e-9:
            raise ConfigError(
                f"the push outlasts the run: push.at + push.duration = {self.push.at:g} + {self.push.duration:g} s "
                f"ends after duration = {self.duration:g} s; shorten push.duration or lengthen the run"
            )
        if (
            abs(self.walker.control_dt / self.sim.physics_dt - round(self.walker.control_dt / self.sim.physics_dt))
            > 1e-9
        ):
            raise ConfigError(
                f"walker.control_dt = {self.walker.control_dt} s must be a multiple of "
                f"sim.physics_dt = {self.sim.physics_dt} s"
            )
        preview = self.walker.horizon * self.walker.control_dt
        if self.gait.step_duration > preview + 1e-9:
            raise ConfigError(
                f"gait.step_duration = {self.gait.step_duration} s is longer than the preview "
                f"horizon (walker.horizon x walker.control_dt = {preview:g} s): the controller would "
                f"not see where the next foot lands; valid range is (0, {preview:g}] s, or raise "
                f"walker.horizon"
            )
        mass = self.robot().setup.kinematics.mass
        check_range(
            f"walker.foot_mass (each foot of the {mass:g} kg robot {self.sim.model!r})",
            self.walker.foot_mass,
            0.0,
            mass / 2.0,
            hi_open=True,
            unit="kg",
        )
        if self.sim.plant == "lipm":
            for name in ("servo_lead_frames", "servo_delay_frames"):
                if getattr(self.walker, name):
                    raise ConfigError(
                        f"walker.{name} = {getattr(self.walker, name)}: the LIPM plant (sim.plant = 'lipm') has no "
                        f"servos; valid value: 0"
                    )
        self.plan()  # the gait must fit the run (raises with the planner's message otherwise)

    def plan(self, left: tuple[float, float] | None = None, right: tuple[float, float] | None = None) -> Any:
        """The footstep plan of this scenario from standing soles at ``left`` / ``right`` (x, y) [m]."""
        from walker.gait import FootstepPlanner

        g = self.gait
        w = g.step_width / 2
        lx, ly = left if left is not None else (0.0, w)
        rx, ry = right if right is not None else (0.0, -w)
        horizon = self.duration if g.stop_at_end else self.duration + 2 * g.step_duration + 2.0
        return (
            FootstepPlanner(standing_time=g.standing_time)
            .plan(
                g.command(self.robot().extras.walk_limits()),
                left=(lx, ly, 0.0),
                right=(rx, ry, 0.0),
                t_start=0.0,
                duration=horizon,
            )
            .footsteps
        )

    def robot(self) -> Any:
        """The robot ``sim.model`` names (:class:`walker.robots.Robot`, loaded once per process: for reading)."""
        from walker.robots import known_robot

        return known_robot(self.sim.model)

    def with_params(self, params: dict[str, Any]) -> Scenario:
        """A copy with dotted-name overrides (``{"push.force": 500}``), validated. A new ``sim.model`` brings its
        robot's defaults for every parameter still at the old robot's (:mod:`walker.experiments.robot_params`)."""
        return override(self, follow_robot(self.flat(), params))

    def to_table(self) -> dict[str, Any]:
        return to_dict(self)

    def flat(self) -> dict[str, Any]:
        return flatten(self)


def walking(duration: float = 10.0, seed: int = 0, **params: Any) -> Scenario:
    """A walk without a push: the scenario ``walker walk`` runs, with dotted-name ``params`` on top (``gait.*``,
    ``walker.*``, ...; ``speed_x``, ``speed_y``, ``turn_rate``, ``step_duration`` and ``schedule`` are short for
    their ``gait.`` names)."""
    gait = {
        f"gait.{k}": params.pop(k)
        for k in ("speed_x", "speed_y", "turn_rate", "step_duration", "schedule")
        if k in params
    }
    base = {"push.force": 0.0, "balance.strategy": "none", "duration": duration, "seed": seed}
    return Scenario(name="walk").with_params({**base, **gait, **params})


def robot_setup(name: str) -> RobotSetup:
    """A new :class:`~walker.control.RobotSetup` of the robot ``sim.model`` names (its kinematics the caller's
    own)."""
    from walker.robots import load_robot, robot_path

    return load_robot(robot_path(name)).setup


def parameters() -> list[str]:
    """Every dotted parameter a scenario accepts (what a sweep or ``--set`` may change)."""
    return parameter_names(Scenario)


def scenario_from_table(table: dict[str, Any], *, source: str = "<table>") -> Scenario:
    table = dict(table)
    head = table.pop("scenario", {})
    if not isinstance(head, dict):
        raise ConfigError(f"[scenario] in {source} must be a table")
    try:
        return from_dict(Scenario, with_robot_defaults({**head, **table}, SimConfig().model))
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def experiments_dir() -> Path:
    """The scenario folder: ``experiments/`` of the repository, or the copy inside an installed package."""
    here = Path(__file__).resolve()
    for candidate in (here.parents[2] / "experiments", here.parents[1] / "_experiments"):
        if candidate.is_dir():
            return candidate
    raise ConfigError("cannot find the experiments/ folder with the scenario files")


def available_scenarios() -> list[str]:
    return sorted(p.stem for p in experiments_dir().glob("*.toml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A scenario by name (``experiments/NAME.toml``) or by path."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = experiments_dir() / f"{name_or_path}.toml"
        if not path.is_file():
            raise ConfigError(f"unknown scenario {str(name_or_path)!r}; available: {', '.join(available_scenarios())}")
    scenario = scenario_from_table(read_toml(path, "scenario file"), source=str(path))
    if scenario.name == "custom":
        scenario = replace(scenario, name=path.stem)
    return scenario
