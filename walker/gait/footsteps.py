"""Footsteps and footstep plans: the contract between planners, balance strategies and the reference ZMP.

Timing convention. Footstep ``i`` is the *support* foot from ``t_begin`` to ``t_end``. Its support starts with a
double support of length ``double_support`` in which the ZMP moves from the previous footstep onto this one; the
rest is single support on this foot, during which the other foot swings to footstep ``i + 1``, which lands at
``t_end`` (= its ``t_begin``). The first two footsteps of a plan are the feet where the robot stands.

Positions are those of the sole frame: the ankle projected onto the ground, world frame, x forward, y left.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Literal

from walker.errors import ConfigError, check_finite

Side = Literal["left", "right"]
SIDES: tuple[Side, Side] = ("left", "right")


def other_side(side: Side) -> Side:
    return "right" if side == "left" else "left"


@dataclass(frozen=True)
class Footstep:
    """One planned foot placement and the time it carries the robot."""

    side: Side
    x: float  # [m] sole-frame origin, world
    y: float  # [m]
    yaw: float  # [rad] about world z
    t_begin: float  # [s] weight transfer onto this foot starts
    t_end: float  # [s] this foot stops being the support (next footstep lands)
    double_support: float = 0.0  # [s] length of the weight transfer at the start of the support

    def __post_init__(self) -> None:
        if self.side not in SIDES:
            raise ConfigError(f"Footstep.side = {self.side!r}; valid choices: 'left', 'right'")
        for name in ("x", "y", "yaw", "t_begin", "t_end", "double_support"):
            check_finite(f"Footstep.{name}", getattr(self, name))
        if self.t_end < self.t_begin:
            raise ConfigError(f"Footstep.t_end = {self.t_end} s is before t_begin = {self.t_begin} s")
        if not 0.0 <= self.double_support <= self.t_end - self.t_begin:
            raise ConfigError(
                f"Footstep.double_support = {self.double_support} s; valid range is "
                f"[0, {self.t_end - self.t_begin:g}] s (the support duration)"
            )

    @property
    def t_single(self) -> float:
        """[s] start of the single support on this foot (the other foot lifts off)."""
        return self.t_begin + self.double_support

    def moved(self, dx: float = 0.0, dy: float = 0.0) -> Footstep:
        x, y = self.x + dx, self.y + dy
        if not (math.isfinite(x) and math.isfinite(y)):
            return replace(self, x=x, y=y)  # raises the validation error
        # Only x and y change, and they are finite: the other checks of __post_init__ still hold, so skip them
        # (a lunge shifts a plan's footsteps every engaged tick; replace() costs 5x more).
        step = object.__new__(type(self))
        object.__setattr__(step, "__dict__", {**self.__dict__, "x": x, "y": y})
        return step


@dataclass(frozen=True)
class FootstepPlan:
    """An ordered, time-contiguous sequence of footsteps (sides alternate)."""

    steps: tuple[Footstep, ...]

    def __post_init__(self) -> None:
        if len(self.steps) < 2:
            raise ConfigError(f"FootstepPlan needs at least the two standing feet, got {len(self.steps)} footsteps")
        for i in range(1, len(self.steps)):
            a, b = self.steps[i - 1], self.steps[i]
            if abs(b.t_begin - a.t_end) > 1e-9:
                raise ConfigError(
                    f"FootstepPlan: footstep {i} begins at {b.t_begin:g} s but footstep {i - 1} ends at {a.t_end:g} s"
                )

    @classmethod
    def of(cls, steps: Sequence[Footstep]) -> FootstepPlan:
        return cls(tuple(steps))

    def __len__(self) -> int:
        return len(self.steps)

    def __iter__(self) -> Iterator[Footstep]:
        return iter(self.steps)

    def __getitem__(self, i: int) -> Footstep:
        return self.steps[i]

    @property
    def t_start(self) -> float:
        return self.steps[0].t_begin

    @property
    def t_final(self) -> float:
        return self.steps[-1].t_end

    @cached_property
    def _ends(self) -> list[float]:
        return [s.t_end for s in self.steps]

    @cached_property
    def _phases(self) -> dict:
        """Memo of :func:`walker.gait.phases.phase_at` (a plan is immutable)."""
        return {}

    @cached_property
    def _phase_lookup(self) -> tuple[list[float], list[float], int, float, dict]:
        """What :func:`walker.gait.phases.phase_at` reads at every call, fetched as one attribute: each footstep's
        ``t_end`` (:attr:`_ends`) and ``t_single``, the last index, :attr:`t_start` and the :attr:`_phases` memo
        (the same floats the properties compute: a plan is immutable)."""
        return self._ends, [s.t_single for s in self.steps], len(self.steps) - 1, self.t_start, self._phases

    def index_at(self, t: float) -> int:
        """Index of the support footstep at time ``t`` (clamped to the plan)."""
        return min(bisect.bisect_right(self._ends, t), len(self.steps) - 1)

    def can_land_early(self, index: int, t: float, margin: float = 0.0) -> bool:
        """Whether footstep ``index`` can land at ``t`` [s] ahead of plan (:meth:`landed_early`): ``t`` lies in the
        previous footstep's single support, from its ``t_single`` to ``margin`` before the planned ``t_begin``."""
        if not 1 <= index < len(self.steps):
            return False
        return self.steps[index - 1].t_single <= t < self.steps[index].t_begin - margin

    def landed_early(self, index: int, t: float) -> FootstepPlan:
        """The plan with footstep ``index`` landed at ``t``, before its planned ``t_begin``: its support, and the
        weight transfer onto it, begin at ``t``, and the previous footstep's support ends there. The single support
        on it starts when planned (``t_single``), so its double support lengthens by ``t_begin - t`` and every
        later footstep keeps its timing.

        Raises:
            ConfigError: if ``index`` has no previous footstep, or ``t`` is not in the previous footstep's single
                support (after its ``t_single``, before ``t_begin`` of footstep ``index``).
        """
        if not 1 <= index < len(self.steps):
            raise ConfigError(f"FootstepPlan.landed_early: index = {index}; valid range is [1, {len(self.steps) - 1}]")
        prev, step = self.steps[index - 1], self.steps[index]
        if not self.can_land_early(index, t):
            raise ConfigError(
                f"FootstepPlan.landed_early: t = {t:g} s; valid range is [{prev.t_single:g}, {step.t_begin:g}) s "
                f"(the single support before footstep {index} lands)"
            )
        landed = replace(step, t_begin=t, double_support=step.t_single - t)
        return FootstepPlan((*self.steps[: index - 1], replace(prev, t_end=t), landed, *self.steps[index + 1 :]))

    def shifted(self, from_index: int, dx: float, dy: float) -> FootstepPlan:
        """The plan with every footstep from ``from_index`` on moved by (dx, dy) (a lunge, paper eqs. 17-19)."""
        if not 0 <= from_index < len(self.steps):
            raise ConfigError(
                f"FootstepPlan.shifted: from_index = {from_index}; valid range is [0, {len(self.steps) - 1}]"
            )
        return FootstepPlan(self.steps[:from_index] + tuple(s.moved(dx, dy) for s in self.steps[from_index:]))
