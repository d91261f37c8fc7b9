"""Which foot carries the robot: a support-foot tracker with hysteresis on the FSR load share.

With s = F_L / (F_L + F_R) the left foot's share of the load, the tracker switches

    right -> left  when s > 1/2 + h,        left -> right  when s < 1/2 - h,

and keeps its state in between and while the robot carries no measurable load. The band 2h keeps the support
foot (and with it the reference of the floating-base reconstruction) from chattering in double support, where
both shares hover around one half.
"""

from __future__ import annotations

from walker.errors import check_choice, check_range
from walker.gait.footsteps import Side


class SupportTracker:
    """Support-foot state machine (module docstring).

    Args:
        hysteresis: h, half-width of the band around an even split, in (0, 0.5).
        min_force: [N] below this total load the state is held.
        initial: starting support foot; by default the more loaded foot at the first update.
    """

    def __init__(self, hysteresis: float = 0.1, min_force: float = 1.0, initial: Side | None = None) -> None:
        self.hysteresis = check_range("SupportTracker.hysteresis", hysteresis, 0.0, 0.5, lo_open=True, hi_open=True)
        self.min_force = check_range("SupportTracker.min_force", min_force, 0.0, unit="N")
        if initial is not None:
            check_choice("SupportTracker.initial", initial, ("left", "right"))
        self.support: Side | None = initial

    def update(self, force_left: float, force_right: float) -> tuple[Side, bool]:
        """The support foot after these totals [N], and whether it just changed."""
        total = force_left + force_right
        previous = self.support
        if total < self.min_force or total <= 0.0:
            if self.support is None:
                self.support = "left"
            return self.support, False
        share = force_left / total
        if self.support is None:
            self.support = "left" if share >= 0.5 else "right"
            return self.support, False
        if self.support == "right" and share > 0.5 + self.hysteresis:
            self.support = "left"
        elif self.support == "left" and share < 0.5 - self.hysteresis:
            self.support = "right"
        return self.support, self.support != previous
