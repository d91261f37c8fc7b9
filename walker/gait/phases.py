"""Gait phases of a footstep plan: which foot supports, which one swings, from where to where, and when.

In the convention of :mod:`walker.gait.footsteps`, during the single support of footstep ``i`` (``i >= 1``,
from ``t_single`` to ``t_end``) the other foot swings from footstep ``i - 1``, where it stood, to footstep ``i
+ 1``, where it lands at ``t_end``. Footstep 0 has no swing (footstep 1 is a standing foot), and nothing
swings during the last footstep (the plan ends standing). Double supports, and the time before ``t_start`` and
after ``t_final``, have both feet on the ground.
"""

from __future__ import annotations

from dataclasses import dataclass

from walker.errors import ConfigError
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
        if self.duration <= 0.0:
            return 1.0
        return min(max((t - self.t_liftoff) / self.duration, 0.0), 1.0)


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


def phase_at(plan: FootstepPlan, t: float) -> GaitPhase:
    """The gait phase at time ``t`` (see the module docstring)."""
    i = plan.index_at(t)
    step = plan[i]
    swinging = step.t_single <= t < step.t_end
    if t < plan.t_start:
        i, swinging = 0, False
    # everything but t depends on (i, swinging) only: computed once per plan and phase
    parts = plan._phases.get((i, swinging))
    if parts is None:
        swing = swing_of(plan, i) if swinging else None
        support = step.side if swing is not None else None
        # While a foot swings, it is still reported at its lift-off footstep (i - 1), never at its target.
        upto = max(i, 1)  # footsteps 0 and 1 are both standing feet
        il, ir = _standing_on(plan, "left", upto), _standing_on(plan, "right", upto)
        parts = plan._phases[(i, swinging)] = (i, support, swing, plan[il], plan[ir], il, ir)
    i, support, swing, left, right, il, ir = parts
    return GaitPhase(t, i, support, swing, left, right, il, ir)
