"""Balance strategies by name, built from a scenario's ``[balance]`` table for the MuJoCo walker."""

from __future__ import annotations

from typing import Any

from walker.balance.limits import StepLimits, TriggerThreshold
from walker.balance.lunge import LungeParams, LungeStrategy
from walker.balance.mpc_qp import SoleRectangle
from walker.errors import check_choice


def step_limits(balance: Any) -> StepLimits:
    return StepLimits(
        max_dx=balance.max_dx,
        max_dy=balance.max_dy,
        min_width=balance.min_width,
        max_width=balance.max_width,
        max_length=balance.max_length,
    )


def make_mpc(scenario: Any) -> Any:
    """The ``mpc`` pattern generator for ``scenario``: LIPM and tick of its walker, limits and weights of its
    ``[balance]`` table, and the gait's speed as the velocity command."""
    from walker.balance.mpc import HerdtMpc, MpcParams, SoleRectangle
    from walker.balance.mpc_walker import MpcWalkerPattern

    b, w = scenario.balance, scenario.walker
    params = MpcParams(
        com_height=w.com_height,
        gravity=w.gravity,
        sample_time=b.mpc_sample_time,
        horizon=b.mpc_horizon,
        control_dt=w.control_dt,
        w_zmp=b.mpc_w_zmp,
        w_jerk=b.mpc_w_jerk,
        sole=SoleRectangle(margin=b.mpc_sole_margin),
        limits=step_limits(b),
        freeze_before_touchdown=b.freeze_before_touchdown,
        solver=b.mpc_solver,
    )
    return MpcWalkerPattern(HerdtMpc(params), (scenario.gait.speed_x, scenario.gait.speed_y))


def make_strategy(scenario: Any) -> Any:
    """The balance hook for ``scenario.balance.strategy`` (None for ``none``: the preview controller alone).

    For ``mpc`` it is a pattern generator (:class:`walker.balance.mpc_walker.MpcWalkerPattern`), which the
    walker takes as ``pattern=`` instead of ``balance=`` (see :func:`is_pattern`).
    """
    from walker.experiments.scenario import STRATEGIES

    b = scenario.balance
    check_choice("balance.strategy", b.strategy, STRATEGIES)
    if b.strategy == "none":
        return None
    if b.strategy == "mpc":
        return make_mpc(scenario)
    if b.strategy == "capture_point":
        from walker.balance.capture_point_strategy import CapturePointStrategy

        return CapturePointStrategy(
            step_limits(b),
            TriggerThreshold(on=b.dcm_threshold, off=b.dcm_release),
            b.freeze_before_touchdown,
            b.dcm_signal,
            b.dcm_gain,
        )
    trigger = TriggerThreshold(on=b.threshold, off=b.release)
    return LungeStrategy(
        LungeParams(
            ratios=tuple(b.ratios),
            trigger=trigger,
            limits=step_limits(b),
            variant=b.variant,
            freeze_before_touchdown=b.freeze_before_touchdown,
            max_lookahead=int(b.lookahead),
            carry_steps=int(b.carry_steps),
            bias_time_constant=b.bias_time_constant,
            end_at_landing=b.end_at_landing,
            shape=b.shape,
            fraction=b.fraction,
            trigger_on=b.lunge_trigger,
            deviation_trigger=TriggerThreshold(on=b.deviation_threshold),
            once=b.deviation_once,
            stance_share=b.stance_share,
            stance_share_axes=b.stance_share_axes,
            sole=SoleRectangle(margin=b.stance_sole_margin),
        )
    )


def is_pattern(strategy: Any) -> bool:
    """Whether ``strategy`` replaces the preview controller (``control``) rather than adjusting steps."""
    return strategy is not None and hasattr(strategy, "control")
