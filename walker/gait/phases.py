"""Gait phases of a footstep plan: which foot supports, which one swings, from where to where, and when.

In the convention of :mod:`walker.gait.footsteps`, during the single support of footstep ``i`` (``i >= 1``,
from ``t_single`` to ``t_end``) the other foot swings from footstep ``i - 1``, where it stood, to footstep ``i
+ 1``, where it lands at ``t_end``. Footstep 0 has no swing (footstep 1 is a standing foot), and nothing
swings during the last footstep (the plan ends standing). Double supports, and the time before ``t_start`` and
after ``t_final``, have both feet on the ground.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Any

from walker.errors import ConfigError
from walker.frozen import frozen_result, make
from walker.gait.footsteps import Footstep, FootstepPlan, Side


@dataclass(frozen=True)
class SwingPhase:
    """One swing of one foot: lift-off from ``liftoff`` at ``t_liftoff``, touch-down on ``touchdown``."""

    side: Side
    index: int  # index of the footstep the foot lands on
    t_liftoff: float  # [s]
    t_touchdown: float  # [s]
    liftoff: Footstep  # the footstep the foot leaves (index - 2)
    touchdown: Footstep  # the footstep it lands on (index)

    @property
    def duration(self) -> float:
        return self.t_touchdown - self.t_liftoff

    def progress(self, t: float) -> float:
        """Phase in [0, 1]: 0 at lift-off, 1 at touch-down (clamped)."""
        # Asked at every tick of a swing: the duration property and the min/max calls written out. The two ifs
        # are min(max(s, 0.0), 1.0) exactly: max keeps s unless 0.0 > s, min keeps it unless 1.0 < s (so a nan,
        # a -0.0 and s's own type pass through as they did).
        duration = self.t_touchdown - self.t_liftoff
        if duration <= 0.0:
            return 1.0
        s = (t - self.t_liftoff) / duration
        if 0.0 > s:
            s = 0.0
        if 1.0 < s:
            s = 1.0
        return s


@frozen_result  # built by GaitPhase._at
@dataclass(frozen=True)
class GaitPhase:
    """The state of the gait at one instant."""

    t: float  # [s]
    index: int  # support footstep index (plan.index_at(t))
    support: Side | None  # the only foot on the ground, or None when both are
    swing: SwingPhase | None  # the swing in progress, if any
    left: Footstep  # where the left foot stands (or lifted off from, while it swings)
    right: Footstep
    left_index: int  # index of ``left`` in the plan
    right_index: int

    @property
    def double_support(self) -> bool:
        return self.support is None

    @classmethod
    def _at(cls, t: float, parts: dict[str, Any]) -> GaitPhase:
        """``GaitPhase(t, **parts)`` without the dataclass ``__init__`` (``parts``: the other fields, in field order).

        :func:`phase_at` builds a phase per call, several per control tick, and the frozen ``__init__`` sets each of
        the eight fields through ``object.__setattr__``; there is nothing to validate, so writing them into the
        instance ``__dict__`` in field order, as ``__init__`` does (:func:`walker.frozen.make`), gives the same
        object (equality, hash, repr, pickling, frozen ``__setattr__``) at a third of the cost (its attributes then
        read some 10-20 ns slower each, see :meth:`FootPose._finite <walker.gait.swing.FootPose._finite>`; a phase
        is read a few times)."""
        return make(cls, {"t": t, **parts})


def swing_of(plan: FootstepPlan, i: int) -> SwingPhase | None:
    """The swing during the single support of footstep ``i``, if it has one."""
    if not 1 <= i < len(plan) - 1:
        return None
    sup, nxt = plan[i], plan[i + 1]
    if sup.t_end <= sup.t_single:
        return None
    if nxt.side == sup.side or plan[i - 1].side != nxt.side:
        raise ConfigError(
            f"footsteps {i - 1}..{i + 1} do not alternate sides "
            f"({plan[i - 1].side}, {sup.side}, {nxt.side}); no swing can be derived"
        )
    return SwingPhase(nxt.side, i + 1, sup.t_single, sup.t_end, plan[i - 1], nxt)


def swing_phases(plan: FootstepPlan) -> tuple[SwingPhase, ...]:
    """Every swing of the plan, in time order."""
    return tuple(s for s in (swing_of(plan, i) for i in range(len(plan))) if s is not None)


def _standing_on(plan: FootstepPlan, side: Side, upto: int) -> int:
    for j in range(upto, -1, -1):
        if plan[j].side == side:
            return j
    raise ConfigError(f"the plan has no {side} footstep among its first {upto + 1}")


def _phase_parts(plan: FootstepPlan, i: int, swinging: bool) -> dict[str, Any]:
    """The fields of ``phase_at(plan, t)`` but ``t``, for support footstep ``i`` and whether a foot swings."""
    swing = swing_of(plan, i) if swinging else None
    support = plan[i].side if swing is not None else None
    # While a foot swings, it is still reported at its lift-off footstep (i - 1), never at its target.
    upto = max(i, 1)  # footsteps 0 and 1 are both standing feet
    il, ir = _standing_on(plan, "left", upto), _standing_on(plan, "right", upto)
    return {
        "index": i,
        "support": support,
        "swing": swing,
        "left": plan[il],
        "right": plan[ir],
        "left_index": il,
        "right_index": ir,
    }


def phase_at(plan: FootstepPlan, t: float) -> GaitPhase:
    """The gait phase at time ``t`` (see the module docstring)."""
    # Called several times per control tick: the plan's per-footstep times come as one cached tuple, and the
    # plan.index_at(t), plan[i].t_single, plan[i].t_end and plan.t_start of the definition are read from it.
    ends, singles, last, t_start, memo = plan._phase_lookup
    i = bisect.bisect_right(ends, t)  # plan.index_at(t): clamped to the last footstep
    if i > last:
        i = last
    swinging = singles[i] <= t < ends[i]
    if t < t_start:
        i, swinging = 0, False
    # everything but t depends on (i, swinging) only: computed once per plan and phase
    parts = memo.get((i, swinging))
    if parts is None:
        parts = memo[(i, swinging)] = _phase_parts(plan, i, swinging)
    return GaitPhase._at(t, parts)
