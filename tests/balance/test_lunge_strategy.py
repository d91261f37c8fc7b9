"""The lunge hook's bookkeeping: the float fast path equals the numpy reference it replaced."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from walker.balance.limits import TriggerThreshold
from walker.balance.lunge import LungeParams, LungeStrategy


class _NumpyReference:
    """The trigger state machine and bias low-pass as first written (numpy arrays, np.hypot)."""

    def __init__(self, params: LungeParams) -> None:
        self.p = params
        self.engaged, self.armed, self.window_end = False, True, None
        self.bias = None

    def update(self, controller, e_now, delta):
        """Returns the correction handed to the engaged path, or None."""
        p = self.p
        magnitude = float(np.hypot(delta[0, 0], delta[0, 1]))
        if self.bias is None:
            self.bias = np.zeros_like(e_now)
        if not self.engaged:
            if p.bias_time_constant > 0:
                self.bias += min(1.0, controller.dt / p.bias_time_constant) * (e_now - self.bias)
            if not self.armed:
                self.armed = magnitude < p.trigger.release
            if not (self.armed and p.trigger.engaged(magnitude, False)):
                return None
            self.engaged, self.armed, self.window_end = True, False, None
        elif not p.trigger.engaged(magnitude, True) or (
            p.end_at_landing and self.window_end is not None and controller.time(controller.k) >= self.window_end
        ):
            self.engaged = False
            return None
        return p.fraction * (e_now - self.bias)


def _ticks(n: int, seed: int):
    """Corrections e (3, 2) and measurement errors delta (2, 2): walking noise with a bias, pushes, NaN errors."""
    rng = np.random.default_rng(seed)
    for k in range(n):
        delta = rng.normal(0.0, 0.001, (2, 2)) + 0.0005
        if k % 97 in range(40, 40 + k % 7 + 3):  # a push: the CoM error grows over a few ticks, then decays
            delta[0] += rng.choice([-1.0, 1.0], 2) * rng.uniform(0.003, 0.02, 2)
        if k % 211 == 5:  # a lost measurement: a NaN error never engages (nor releases) a lunge
            delta[0, k % 2] = np.nan
        e = rng.normal(0.0, 1e-4, (3, 2)) + np.array([[1e-5], [-2e-5], [3e-5]])
        yield k, e, delta


@pytest.mark.parametrize(
    ("tau", "fraction", "end_at_landing"), [(1.0, 1.0, True), (0.05, 0.6, False), (0.0, 1.0, True)]
)
def test_fast_path_gives_the_same_state_as_the_numpy_reference(tau, fraction, end_at_landing):
    params = LungeParams(
        trigger=TriggerThreshold(on=0.004, off=0.002),
        bias_time_constant=tau,
        fraction=fraction,
        end_at_landing=end_at_landing,
    )
    strategy, ref = LungeStrategy(params), _NumpyReference(params)
    handed: list[np.ndarray] = []

    def engaged_path(controller, T, e):
        handed.append(e)
        if strategy._window_end is None:
            strategy._window_end = controller.time(controller.k) + 0.05

    strategy._lunge = engaged_path  # the engaged path itself is checked bit for bit by the push runs
    controller = SimpleNamespace(plan="plan", dt=0.01, k=0)
    controller.time = lambda k: 0.01 * k
    engaged_ticks, events, was = 0, 0, False
    for k, e, delta in _ticks(3000, seed=7):
        controller.k = k
        n_before = len(handed)
        strategy.update(controller, k - 1, e, delta)
        expected = ref.update(controller, e, delta)
        if expected is not None and ref.window_end is None:
            ref.window_end = controller.time(k) + 0.05
        assert (strategy._engaged, strategy._armed, strategy._window_end) == (ref.engaged, ref.armed, ref.window_end)
        assert np.array_equal(np.reshape(strategy._bias, (3, 2)), ref.bias)  # bit for bit
        if expected is None:
            assert len(handed) == n_before
        else:
            assert len(handed) == n_before + 1 and np.array_equal(handed[-1], expected)
            engaged_ticks += 1
        events += ref.engaged and not was
        was = ref.engaged
    assert events > 20 and engaged_ticks > 2 * events  # lunges engaged, stayed engaged and were released
    assert (np.any(ref.bias != 0.0)) == (tau > 0)


def test_the_lunges_incremental_reference_equals_the_full_recompute_of_the_moved_plan():
    """A moved footstep changes the plan's reference ZMP by a ramp over its double support and a constant after
    it (the reference is piecewise linear in the footstep positions), which is what the lunge adds instead of
    recomputing the whole reference. (Not for the plan's last footstep, where the reference ends halfway between
    the last two: the lunge's lookahead never reaches it in a walk that keeps walking.)"""
    from walker.control import WalkerConfig, WalkingController, nao_like_setup
    from walker.control.walking_controller import Modification
    from walker.experiments.scenario import Scenario

    setup = nao_like_setup()
    soles = setup.sole_positions()
    plan = Scenario(duration=9.0).plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    ctrl = WalkingController(setup, plan, WalkerConfig())
    strategy = LungeStrategy(LungeParams(shape="ramp"))
    rng = np.random.default_rng(3)
    assert len(plan) >= 8
    moves = [(4, (0.0, -0.03)), (4, (0.01, 0.004)), (5, (-0.02, 0.02)), (2, (0.005, -0.05))]
    moves += [(int(rng.integers(2, len(plan) - 1)), tuple(rng.normal(0, 0.03, 2))) for _ in range(6)]
    for index, applied in moves:
        before = ctrl.ref.copy()
        moved = ctrl.plan.shifted(index, *applied)
        frame, shift = strategy._reference_change(ctrl, moved, index, np.array(applied))
        ctrl.apply(Modification(frame=frame, shift=shift, plan=moved, requested=np.array(applied)))
        full = ctrl._reference(moved)
        assert np.abs(ctrl.ref - full).max() < 1e-12
        changed = np.flatnonzero(np.abs(ctrl.ref - before).max(axis=1) > 1e-12)
        assert changed[0] == frame + 1 and np.allclose(ctrl.ref[-1] - before[-1], applied)  # ramp, then all of it


@pytest.mark.parametrize("carry_steps", [0, 1])
def test_what_the_step_limits_clip_goes_to_the_next_footstep_only_with_carry_steps(carry_steps):
    """``carry_steps = 0`` drops the clipped part of a lunge (kept in ``unapplied``) instead of moving the next
    footstep by it: the footstep after the lunge step stays where the plan had it."""
    from walker.control import WalkerConfig, WalkingController, nao_like_setup
    from walker.experiments.scenario import Scenario

    setup = nao_like_setup()
    soles = setup.sole_positions()
    plan = Scenario(duration=9.0).plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    ctrl = WalkingController(setup, plan, WalkerConfig())
    strategy = LungeStrategy(LungeParams(carry_steps=carry_steps))
    strategy._first_tick(ctrl)
    target = 4
    ctrl.k = round((plan[target].t_begin - ctrl.t0) / ctrl.dt) - 20  # 0.2 s before footstep 4 lands
    e = np.array([[0.03, 0.0], [0.0, 0.0], [0.0, 0.0]])  # 3 cm of CoM error forward: far beyond max_dx
    assert strategy._lunge(ctrl, ctrl.k, e)
    limit = strategy.params.limits.max_dx
    moved = [ctrl.plan[i].x - plan[i].x for i in range(len(plan))]
    rec = strategy.steps[target]
    assert moved[target] == pytest.approx(limit) and rec["applied"][0] == pytest.approx(limit)
    assert rec["requested"][0] > 1.5 * limit  # G_e(t) of a footstep 0.2 s away: about 3x the CoM error
    assert rec["clipped"][0] == pytest.approx(rec["requested"][0] - limit)
    after = rec["requested"][0] - limit  # what footstep 5 is asked to take on top
    if carry_steps == 0:
        assert moved[target + 1] == pytest.approx(limit)  # shifted with footstep 4, nothing more
        assert strategy.unapplied[0] == pytest.approx(after)
    else:
        assert moved[target + 1] == pytest.approx(limit + min(after, limit))
        assert strategy.unapplied[0] == pytest.approx(max(after - limit, 0.0))
    assert all(m == 0.0 for m in moved[:target])
