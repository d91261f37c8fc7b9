"""The interface through which balance strategies plug into the walker.

Two kinds of strategy exist:

* a :class:`StepAdjuster` (``none``, ``lunge``, ``capture_point``) runs next to the preview controller:
  once per control tick it looks at the estimated LIPM state and the footstep plan and may return a
  :class:`~walker.balance.limits.StepAdjustment`, which the walker applies to the plan (and hence to
  the reference ZMP) and logs;
* a :class:`PatternGenerator` (``mpc``) replaces the preview controller: once per tick it returns the
  CoM reference for the next tick and the footstep plan it chose.

Both receive a :class:`LipmEstimate`, the per-plane LIPM state the walker's observer provides.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from walker.balance.limits import StepAdjustment
from walker.errors import ConfigError, check_choice, check_finite
from walker.gait.footsteps import FootstepPlan


@dataclass(frozen=True)
class LipmEstimate:
    """Estimated LIPM state at time ``t``, per plane (index 0 = x forward, 1 = y left), world frame."""

    t: float  # [s]
    com: np.ndarray  # [m] (2,) CoM position c
    com_vel: np.ndarray  # [m/s] (2,) CoM velocity c'
    zmp: np.ndarray  # [m] (2,) ZMP p
    observer_error: np.ndarray | None = None  # (2, 3) e(T) of paper eq. 14 per plane (the lunge uses it)

    def __post_init__(self) -> None:
        for name in ("com", "com_vel", "zmp"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != (2,):
                raise ConfigError(f"LipmEstimate.{name} must have shape (2,), got {a.shape}")
            if not (math.isfinite(a[0]) and math.isfinite(a[1])):  # cheap: this runs every tick
                check_finite(f"LipmEstimate.{name}", a)
            object.__setattr__(self, name, a)

    def dcm(self, omega: float) -> np.ndarray:
        """[m] divergent component of motion xi = c + c'/omega."""
        return self.com + self.com_vel / omega

    def com_acc(self, omega: float) -> np.ndarray:
        """[m/s^2] CoM acceleration implied by the LIPM: c'' = omega^2 (c - p)."""
        return omega**2 * (self.com - self.zmp)


@runtime_checkable
class StepAdjuster(Protocol):
    """A footstep-adjusting balance strategy, called once per control tick."""

    name: str

    def reset(self) -> None:
        """Forget any internal state (trigger engagement) before a new run."""

    def adjust(self, est: LipmEstimate, plan: FootstepPlan, nominal: FootstepPlan) -> StepAdjustment | None:
        """An adjustment of ``plan`` (the current, possibly adjusted plan) or None.

        ``nominal`` is the unadjusted plan from the gait planner; per-step limits are cumulative w.r.t.
        it. The walker applies the result with ``plan = adjustment.apply(plan)``.
        """
        ...


@dataclass(frozen=True)
class PatternOutput:
    """What a pattern generator commands for the next tick."""

    com: np.ndarray  # [m] (2,) CoM reference at t + dt
    com_vel: np.ndarray  # [m/s] (2,)
    com_acc: np.ndarray  # [m/s^2] (2,)
    zmp: np.ndarray  # [m] (2,) ZMP of the reference at t + dt
    plan: FootstepPlan  # the plan with the footsteps the generator chose
    solve_time_s: float = 0.0  # [s] wall time of the optimisation in this tick


@runtime_checkable
class PatternGenerator(Protocol):
    """An alternative to the preview controller that also chooses the footsteps (e.g. the MPC).

    The plan passed in supplies the step timing and sides (and the feet on the ground); the generator
    returns it with the footstep positions it chose. ``velocity_command`` [m/s] (x, y) is the walking
    speed it tracks.
    """

    name: str
    velocity_command: np.ndarray

    def step(self, est: LipmEstimate, plan: FootstepPlan) -> PatternOutput:
        """Advance one control tick from the estimated state (CoM acceleration from ``est.com_acc``)."""
        ...


class NoAdjustment:
    """The ``none`` strategy: never touches the plan (the preview controller balances alone)."""

    name = "none"

    def reset(self) -> None:
        pass

    def adjust(self, est: LipmEstimate, plan: FootstepPlan, nominal: FootstepPlan) -> StepAdjustment | None:
        return None


def _capture_point(**params: Any) -> StepAdjuster:
    from walker.balance.capture_point import CapturePointAdjuster, CapturePointParams

    return CapturePointAdjuster(CapturePointParams(**params))


ADJUSTERS: dict[str, Callable[..., StepAdjuster]] = {
    "none": lambda **params: NoAdjustment(),
    "capture_point": _capture_point,
}
"""Registered step adjusters by ``--balance`` name (the lead registers ``lunge`` here)."""


def make_adjuster(name: str, **params: Any) -> StepAdjuster:
    """Build the step adjuster registered as ``name`` with its parameters."""
    check_choice("balance", name, ADJUSTERS)
    if name == "none" and params:
        raise ConfigError(f"balance 'none' takes no parameters, got {', '.join(sorted(params))}")
    return ADJUSTERS[name](**params)
