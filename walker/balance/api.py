"""The one interface between the walker and its balance strategies: a read-only view in, a plan change out.

Once per control tick the walker hands a strategy a :class:`BalanceView`, a snapshot of what it knows at that
tick (the footstep plan, the reference ZMP, the preview gains, the observer's state and this tick's correction,
the state estimate) with nothing in it that could change the walker. The strategy returns a :class:`PlanChange`
or None; only the walker applies a plan change, to everything that depends on the plan (the reference ZMP, the
feet trajectory, the feet point masses' terms).

Two roles:

* a :class:`BalanceStrategy` (``lunge``, ``capture_point``) runs beside the preview controller and may move
  footsteps (:meth:`BalanceStrategy.decide`);
* a :class:`PatternLaw` (``mpc``) replaces the preview law: it returns the ZMP rate u(k) of the tick and the
  footsteps it chose (:meth:`PatternLaw.control`).

The view is built by the walker's LIPM half (:mod:`walker.control.lipm_walker`), in the whole-body
walker and on the 3D-LIPM plant alike, so every strategy runs unchanged on both.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from walker.errors import ConfigError
from walker.gait.footsteps import FootstepPlan
from walker.lipm import Correction, PreviewGains


def frozen_array(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a`` (the view's owner keeps writing the array; the strategy cannot)."""
    v = a.view()
    v.flags.writeable = False
    return v


@dataclass(frozen=True)
class PlanChange:
    """A change of the footstep plan, and of the reference ZMP with it (the one modification type).

    ``shift`` is what the change adds to the reference ZMP from ``frame`` on: a (2,) step (the paper's p^m,
    eqs. 17-18), or an (n, 2) profile whose last row holds to the end; None lets the reference follow the new
    plan's own reference ZMP (the difference between the two plans' references is added, so an earlier
    modification of another shape stays as it was).
    """

    plan: FootstepPlan  # the plan with the footsteps moved
    frame: int  # first reference frame the change applies to
    shift: np.ndarray | None = None  # [m] (2,) or (n, 2); None: follow the plan's reference
    requested: np.ndarray = field(default_factory=lambda: np.zeros(2))  # [m] (2,) what was asked before limits
    note: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.plan, FootstepPlan):
            raise ConfigError(f"PlanChange.plan must be a FootstepPlan, got {type(self.plan).__name__}")
        if self.shift is not None:
            shift = np.asarray(self.shift, dtype=float)
            if shift.shape != (2,) and (shift.ndim != 2 or shift.shape[1] != 2 or len(shift) == 0):
                raise ConfigError(f"PlanChange.shift must have shape (2,) or (n, 2), got {shift.shape}")
            object.__setattr__(self, "shift", shift)


@dataclass(frozen=True)
class BalanceView:
    """What a strategy may read at one tick (module docstring). Frames count from the pattern's frame 0 at
    time ``t0``; arrays are read-only.

    ``T`` is the frame whose error ``correction`` enters the state of frame ``T + 1`` (paper eq. 15): ``k - 1``
    with a measurement delay, ``k`` without.
    """

    k: int  # [frames] this tick's pattern frame
    t0: float  # [s] time of frame 0
    dt: float  # [s] frame period
    delay: int  # [frames] age of the measurements the observer corrects with
    gains: PreviewGains  # the preview controller's gains (and its LIPM: gains.lipm)
    plan: FootstepPlan  # the current plan
    nominal: FootstepPlan  # the plan as first given (limits are cumulative against it)
    reference: np.ndarray  # [m] (frames, 2) the whole robot's reference ZMP, every frame of the run
    window: np.ndarray  # [m] (N + 2, 2) the LIPM's reference over frames k .. k + 1 + N
    x_hat: np.ndarray  # (3, 2) the observer's current state x_hat(k), rows (c, dc/dt, p), columns (x, y)
    correction: Correction  # this tick's measurement error and the corrections it caused
    landed: frozenset[int] = frozenset()  # footsteps an early touch-down fixed where the foot hit the ground
    estimate: Any = None  # walker.estimation.Estimate of this tick (None where there is no estimator)
    # change -> (N + 2, 2) what applying ``change`` now would add to the LIPM's reference window of frame T + 1,
    # the window u(T + 1) previews (computed on a copy: nothing of the walker changes)
    response: Callable[[PlanChange], np.ndarray] | None = None

    @property
    def T(self) -> int:
        return self.correction.T

    @property
    def time(self) -> float:
        """[s] time of frame k."""
        return self.time_of(self.k)

    @property
    def omega(self) -> float:
        return self.gains.lipm.omega

    def time_of(self, frame: int) -> float:
        return self.t0 + frame * self.dt

    def frame_of(self, t: float) -> int:
        """The frame of time ``t`` [s] (rounded), within the reference."""
        return min(max(round((t - self.t0) / self.dt), 0), len(self.reference) - 1)


@runtime_checkable
class BalanceStrategy(Protocol):
    """A strategy beside the preview controller: once per tick, a plan change or None."""

    name: str

    def decide(self, view: BalanceView) -> PlanChange | None: ...

    @property
    def events(self) -> list[dict[str, Any]]:
        """What it did, one JSON-ready record per modified footstep (for summaries)."""
        ...


@runtime_checkable
class PatternLaw(Protocol):
    """A replacement of the preview law: once per tick, u(k) (2,) and the footsteps it chose (or None)."""

    name: str

    def control(self, view: BalanceView) -> tuple[np.ndarray, PlanChange | None]: ...

    def reference_now(self) -> np.ndarray | None:
        """[m] (2,) the ZMP it plans for this tick's frame (logged as the reference ZMP), None before the first."""
        ...

    @property
    def events(self) -> list[dict[str, Any]]: ...
