"""Balance strategies by name, built from a scenario's ``[balance]`` table for the MuJoCo walker."""

from __future__ import annotations

from typing import Any

from walker.balance.limits import StepLimits, TriggerThreshold
from walker.balance.lunge import LungeParams, LungeStrategy
from walker.errors import check_choice


def step_limits(balance: Any) -> StepLimits:
    return StepLimits(max_dx=balance.max_dx, max_dy=balance.max_dy, min_width=balance.min_width,
                      max_width=balance.max_width, max_length=balance.max_length)


def make_strategy(scenario: Any) -> Any:
    """The balance hook for ``scenario.balance.strategy`` (None for ``none``: the preview controller alone)."""
    from walker.experiments.scenario import STRATEGIES

    b = scenario.balance
    check_choice("balance.strategy", b.strategy, STRATEGIES)
    if b.strategy == "none":
        return None
    trigger = TriggerThreshold(on=b.threshold, off=b.release)
    if b.strategy == "capture_point":
        from walker.balance.capture_point_strategy import CapturePointStrategy

        return CapturePointStrategy(step_limits(b), trigger, b.freeze_before_touchdown)
    return LungeStrategy(LungeParams(ratios=tuple(b.ratios), trigger=trigger, limits=step_limits(b),
                                     variant=b.variant, freeze_before_touchdown=b.freeze_before_touchdown,
                                     max_lookahead=int(b.lookahead), carry_steps=int(b.carry_steps),
                                     bias_time_constant=b.bias_time_constant, end_at_landing=b.end_at_landing,
                                     shape=b.shape, fraction=b.fraction))
