"""Walking commands and the limits a walker accepts them within.

A :class:`WalkCommand` is what a user (or a behaviour) asks for: a body twist (forward and lateral speed, turn
rate) and the step timing and width. :class:`WalkLimits` holds what the robot can do; a command is validated
against its limits when it is built, so a command that exists is one the planner can execute.

Per-step limits matter more than speed limits: in steady walking the body moves ``speed * step_duration`` per
step, so a forward step (swing foot ahead of the support foot) is ``speed_x * step_duration`` long, while a
lateral or turning step is led by the foot on the side of the motion, which opens by ``2 * speed_y *
step_duration`` (or ``2 * turn_rate * step_duration``) before the other foot closes up (see
:mod:`walker.gait.planner`). The valid speed range given in an error message is therefore the intersection of
the speed limit and what the step limit allows at the commanded step duration.

Default limits (:data:`NAO_LIMITS`), for a Nao-scale robot (leg ~0.2 m, CoM ~0.26 m, feet 0.155 x 0.09 m):

* speeds: forward 0.20 m/s, backward 0.10 m/s, sideways 0.10 m/s, turning 0.5 rad/s. RoboCup engines reach
  0.25 m/s forward, 0.15 m/s backward and 0.2 m/s sideways with 0.25 s steps (B-Human, Nao Devils); a
  preview-control walk with 0.5-1 s steps is slower, and we keep a margin below those numbers.
* per step: forward 0.08 m, backward 0.05 m, lateral opening 0.08 m, yaw opening 0.5 rad (HULKs' step volume
  is 0.045 m forward, 0.03 m backward, 0.10 m outward, 0.5 rad at 0.235 s steps; longer steps allow longer
  strides, the paper walks 5 cm steps at 1 s).
* step duration [0.2, 2.0] s (competition walks use 0.235-0.5 s, the paper 1 s).
* step width [0.08, 0.16] m between sole frames: the Nao's soles reach 38.8 mm inwards of the sole frame, so
  two feet closer than ~0.08 m touch; its hips are 0.10 m apart (RoboCup walks use 0.10-0.104 m).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from walker.errors import ConfigError, check_range


@dataclass(frozen=True)
class WalkLimits:
    """What a robot's walk can do; :class:`WalkCommand` is validated against it."""

    max_speed_forward: float = 0.20  # [m/s]
    max_speed_backward: float = 0.10  # [m/s] magnitude
    max_speed_lateral: float = 0.10  # [m/s] magnitude, either side
    max_turn_rate: float = 0.5  # [rad/s] magnitude, either way
    max_step_forward: float = 0.08  # [m] swing sole ahead of the support sole
    max_step_backward: float = 0.05  # [m] swing sole behind the support sole (magnitude)
    max_step_lateral: float = 0.08  # [m] opening of a lateral step beyond the step width
    max_step_yaw: float = 0.5  # [rad] yaw opening of a turning step
    min_step_duration: float = 0.2  # [s]
    max_step_duration: float = 2.0  # [s]
    min_step_width: float = 0.08  # [m] closest the sole frames may come laterally
    max_step_width: float = 0.16  # [m]

    def __post_init__(self) -> None:
        for name in (
            "max_speed_forward",
            "max_speed_backward",
            "max_speed_lateral",
            "max_turn_rate",
            "max_step_forward",
            "max_step_backward",
            "max_step_lateral",
            "max_step_yaw",
            "min_step_duration",
            "min_step_width",
        ):
            check_range(f"WalkLimits.{name}", getattr(self, name), lo=0.0, lo_open=True)
        check_range("WalkLimits.max_step_duration", self.max_step_duration, lo=self.min_step_duration, unit="s")
        check_range("WalkLimits.max_step_width", self.max_step_width, lo=self.min_step_width, unit="m")


NAO_LIMITS = WalkLimits()


def _check_speed(
    field_name: str,
    value: float,
    speed_lo: float,
    speed_hi: float,
    step_lo: float,
    step_hi: float,
    step_duration: float,
    per_step: float,
    unit: str,
) -> None:
    """Range check of a speed against its speed limit and the per-step limit at this step duration.

    ``per_step``: how many times ``speed * step_duration`` one step covers (1 forward, 2 leading a step).
    """
    lo = max(speed_lo, step_lo / (per_step * step_duration))
    hi = min(speed_hi, step_hi / (per_step * step_duration))
    try:
        check_range(field_name, value, lo, hi, unit=unit)
    except ConfigError as exc:
        raise ConfigError(
            f"{exc} (speed limits [{speed_lo:g}, {speed_hi:g}] {unit}, "
            f"step limits [{step_lo:g}, {step_hi:g}] per step at step_duration {step_duration:g} s)"
        ) from None


@dataclass(frozen=True)
class WalkCommand:
    """A walking command: body twist (x forward, y left, yaw counter-clockwise) and step timing.

    ``double_support`` is the share of each step spent on both feet, during which the ZMP moves onto the new
    support foot; the swing foot is in the air for ``(1 - double_support) * step_duration``.
    """

    speed_x: float = 0.0  # [m/s] forward (+) / backward (-)
    speed_y: float = 0.0  # [m/s] left (+) / right (-)
    turn_rate: float = 0.0  # [rad/s] counter-clockwise (+)
    step_duration: float = 0.5  # [s] from one touch-down to the next
    double_support: float = 0.2  # [-] share of the step on both feet, in [0, 1)
    step_width: float = 0.10  # [m] lateral distance between the two sole frames in stance (walking sideways: the
    # mean of the alternating stance, see walker.gait.planner.lateral_closed_width)
    limits: WalkLimits = field(default=NAO_LIMITS, repr=False)

    def __post_init__(self) -> None:
        lim = self.limits
        if not isinstance(lim, WalkLimits):
            raise ConfigError(f"WalkCommand.limits must be a WalkLimits, got {type(lim).__name__}")
        T = check_range(
            "WalkCommand.step_duration",
            self.step_duration,
            lim.min_step_duration,
            lim.max_step_duration,
            unit="s",
        )
        check_range("WalkCommand.double_support", self.double_support, 0.0, 1.0, hi_open=True)
        check_range("WalkCommand.step_width", self.step_width, lim.min_step_width, lim.max_step_width, unit="m")
        _check_speed(
            "WalkCommand.speed_x",
            self.speed_x,
            -lim.max_speed_backward,
            lim.max_speed_forward,
            -lim.max_step_backward,
            lim.max_step_forward,
            T,
            1.0,
            "m/s",
        )
        _check_speed(
            "WalkCommand.speed_y",
            self.speed_y,
            -lim.max_speed_lateral,
            lim.max_speed_lateral,
            -lim.max_step_lateral,
            lim.max_step_lateral,
            T,
            2.0,
            "m/s",
        )
        _check_speed(
            "WalkCommand.turn_rate",
            self.turn_rate,
            -lim.max_turn_rate,
            lim.max_turn_rate,
            -lim.max_step_yaw,
            lim.max_step_yaw,
            T,
            2.0,
            "rad/s",
        )

    @property
    def double_support_time(self) -> float:
        """[s] length of the double support of each step."""
        return self.double_support * self.step_duration

    @property
    def single_support_time(self) -> float:
        """[s] time the swing foot is in the air."""
        return self.step_duration - self.double_support_time

    @property
    def is_standing(self) -> bool:
        return self.speed_x == 0.0 and self.speed_y == 0.0 and self.turn_rate == 0.0
