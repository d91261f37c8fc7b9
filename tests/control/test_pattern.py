"""The pattern (plan, reference ZMP, feet, feet terms) and the three-mass model it carries.

The lazily filled terms equal a full computation, before and after a plan change; the body/whole conversions are
inverse to each other and follow from the moment balance; a plan change moves reference, feet and terms at once.
"""

from __future__ import annotations

import numpy as np
import pytest

from walker.balance.api import PlanChange
from walker.control import WalkerConfig
from walker.control.body_model import FootMasses
from walker.control.pattern import Pattern
from walker.errors import ConfigError
from walker.experiments.scenario import Scenario
from walker.gait import FeetTrajectory
from walker.robots import load_robot

SETUP = load_robot("nao_like").setup
SOLES = SETUP.sole_positions()
MASS = SETUP.kinematics.mass


def _plan(duration=6.0, **params):
    scenario = Scenario(duration=duration).with_params(params)
    return scenario.plan(tuple(SOLES["left"][:2]), tuple(SOLES["right"][:2]))


def _full(pattern: Pattern, feet: FeetTrajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples of every frame from ``feet`` and the terms of all of them at once (edges without acceleration)."""
    n = len(pattern.ref)
    samples = np.array(
        [[(p.x, p.y, p.z) for p in (feet.poses(pattern.time(j))[s] for s in ("left", "right"))] for j in range(n)]
    )
    D, S = pattern.body.terms(np.concatenate([samples[:1], samples, samples[-1:]]))
    return samples, D, S


def test_lazy_terms_filled_tick_by_tick_equal_the_full_computation():
    plan = _plan()
    pattern = Pattern(plan, WalkerConfig(), MASS, 0.0)
    for k in range(len(pattern.ref)):  # what the walker asks for, a frame per tick
        pattern.window(min(k, len(pattern.ref) - 1))
    pattern.ensure(len(pattern.ref))
    samples, D, S = _full(pattern, FeetTrajectory(plan, height=WalkerConfig().step_height))
    assert np.array_equal(pattern.samples, samples)
    np.testing.assert_allclose(pattern.D, D, rtol=0, atol=1e-9)
    np.testing.assert_allclose(pattern.S, S, rtol=0, atol=1e-9)
    assert np.ptp(pattern.D) > 1.0  # the swings' vertical accelerations are in it


def test_a_plan_change_moves_reference_feet_and_terms_from_its_frame_on():
    plan = _plan()
    pattern = Pattern(plan, WalkerConfig(), MASS, 0.0)
    pattern.ensure(len(pattern.ref))
    before = pattern.ref.copy()
    k = 150
    nxt = next(i for i, step in enumerate(plan) if step.t_begin > pattern.time(k))
    moved = plan.shifted(nxt, 0.0, 0.03)
    f = pattern.frame(plan[nxt].t_begin)
    shift = pattern.apply(PlanChange(moved, frame=f, shift=np.array([0.0, 0.03])), k)
    assert pattern.plan is moved and pattern.feet.plan is moved
    np.testing.assert_array_equal(shift, [0.0, 0.03])
    np.testing.assert_array_equal(pattern.ref[:f], before[:f])
    np.testing.assert_allclose(pattern.ref[f:] - before[f:], np.broadcast_to([0.0, 0.03], (len(before) - f, 2)))
    pattern.ensure(len(pattern.ref))
    feet = FeetTrajectory(plan, height=WalkerConfig().step_height)
    feet.replan(moved, pattern.time(k))
    samples, _, S = _full(pattern, feet)
    tail = slice(k, None)
    assert np.array_equal(pattern.samples[tail], samples[tail])
    np.testing.assert_allclose(pattern.S[tail], S[tail], rtol=0, atol=1e-9)
    assert not np.allclose(samples[tail], _full(pattern, FeetTrajectory(plan, height=0.02))[0][tail])  # real change


def test_a_plan_following_change_adds_the_difference_of_the_plans_references():
    # a reference shaped by an earlier change (a step at a landing) keeps its shape when a later change lets the
    # reference follow its plan (an early touch-down)
    plan = _plan(duration=9.0)
    pattern = Pattern(plan, WalkerConfig(), MASS, 0.0)
    nominal = pattern.ref.copy()
    lunge = plan.shifted(4, 0.0, 0.02)
    f = pattern.frame(plan[4].t_begin)
    pattern.apply(PlanChange(lunge, frame=f, shift=np.array([0.0, 0.02])), 50)
    stepped = pattern.ref.copy()
    landed = lunge.shifted(6, 0.01, 0.0)
    pattern.apply(PlanChange(landed, frame=f + 50), 60)
    own = Pattern(landed, WalkerConfig(), MASS, 0.0).ref - Pattern(lunge, WalkerConfig(), MASS, 0.0).ref
    np.testing.assert_allclose(pattern.ref[f + 50 :], stepped[f + 50 :] + own[f + 50 :], atol=1e-12)
    np.testing.assert_array_equal(pattern.ref[: f + 50], stepped[: f + 50])
    assert np.max(np.abs(stepped - nominal)) == pytest.approx(0.02)


@pytest.mark.parametrize("early_transfer", [False, True])
def test_an_early_touch_down_keeps_the_lunges_step(early_transfer):
    """The lunge moved footstep 4 with a step of the reference at its landing (the paper's p^m); the foot touches
    down 120 ms early, short of the moved target: the plan takes the landed position (and, with the early
    transfer, the earlier support), and the reference follows that plan's change while keeping the lunge's own
    shape (what the step adds beyond the plan's ramp)."""
    plan = _plan(duration=9.0)
    config = WalkerConfig()
    pattern = Pattern(plan, config, MASS, 0.0)
    lunge = plan.shifted(4, 0.0, 0.02)
    f = pattern.frame(plan[4].t_begin)
    pattern.apply(PlanChange(lunge, frame=f, shift=np.array([0.0, 0.02])), f - 30)
    own_shape = pattern.ref - Pattern(lunge, config, MASS, 0.0).ref  # the step beyond the lunged plan's ramp
    assert np.abs(own_shape).max() > 0.005
    k = f - 12
    change = pattern.touch_down(plan[4].side, 4, pattern.time(k), k + 1, early_transfer)
    assert change is not None
    landed = change.plan[4]
    assert np.hypot(landed.x - lunge[4].x, landed.y - lunge[4].y) > 1e-3  # short of the lunge's target
    assert (landed.t_begin < plan[4].t_begin) == early_transfer
    pattern.apply(change, k)
    shape_after = pattern.ref - Pattern(change.plan, config, MASS, 0.0).ref
    np.testing.assert_allclose(shape_after[k + 1 :], own_shape[k + 1 :], atol=1e-12)


def test_shift_profiles_hold_their_last_row():
    plan = _plan()
    pattern = Pattern(plan, WalkerConfig(), MASS, 0.0)
    before = pattern.ref.copy()
    ramp = np.linspace(0.0, 1.0, 11)[:, None] * np.array([0.01, -0.02])
    pattern.apply(PlanChange(plan.shifted(4, 0.01, -0.02), frame=200, shift=ramp), 100)
    np.testing.assert_allclose(pattern.ref[200:211] - before[200:211], ramp)
    np.testing.assert_allclose(pattern.ref[211:] - before[211:], np.broadcast_to([0.01, -0.02], (len(before) - 211, 2)))


def test_three_mass_conversions_are_inverse_and_satisfy_the_moment_balance():
    body = FootMasses(mass=5.3, foot_mass=1.2, height=0.03, gravity=9.81, dt=0.01)
    rng = np.random.default_rng(2)
    feet = rng.normal(0.0, 0.05, (5, 2, 3))
    feet[:, :, 2] = np.abs(feet[:, :, 2])
    D, S = body.terms(feet)
    com, zmp = rng.normal(0.0, 0.05, 2), rng.normal(0.0, 0.05, 2)
    mid = feet[2]
    np.testing.assert_allclose(body.whole_com(body.body_com(com, mid), mid), com, atol=1e-15)
    np.testing.assert_allclose(body.whole_zmp(body.body_zmp(zmp, D[1], S[1]), D[1], S[1]), zmp, atol=1e-15)
    # the moments about the ZMP of the body (at its LIPM ZMP) and of the feet point masses balance (x plane)
    acc = (feet[3] - 2 * feet[2] + feet[1]) / 1e-4
    p_b = body.body_zmp(zmp, D[1], S[1])
    lhs = zmp[0] * (body.mass * 9.81 + 1.2 * acc[:, 2].sum())
    rhs = body.body_mass * 9.81 * p_b[0] + 1.2 * sum(
        mid[i, 0] * (9.81 + acc[i, 2]) - (mid[i, 2] + 0.03) * acc[i, 0] for i in range(2)
    )
    assert lhs == pytest.approx(rhs, abs=1e-12)
    plain = FootMasses(mass=5.3, foot_mass=0.0, height=0.03, gravity=9.81, dt=0.01)
    assert np.array_equal(plain.body_com(com, mid), com) and np.array_equal(plain.whole_zmp(zmp, 9.0, S[0]), zmp)


def test_bad_masses_are_refused_by_name():
    with pytest.raises(ConfigError, match=r"walker.foot_mass = 3.0 kg is out of range; valid range is \[0, 2.65\)"):
        FootMasses(mass=5.3, foot_mass=3.0, height=0.03, gravity=9.81, dt=0.01)
    with pytest.raises(ConfigError, match="before the pattern starts"):
        Pattern(_plan(), WalkerConfig(), MASS, 100.0)


def test_one_frames_terms_on_floats_equal_the_array_form_bit_for_bit():
    body = FootMasses(MASS, 1.2, 0.03, 9.81, 0.01)
    rng = np.random.default_rng(5)
    for _ in range(300):
        block = rng.normal(scale=0.1, size=(3, 2, 3))
        D, S = body.terms(block)
        d, s = body.frame_terms(*block.tolist())
        assert d == D[0] and s == tuple(S[0].tolist())


def test_the_cached_body_reference_equals_the_conversion_of_the_current_reference():
    plan = _plan()
    pattern = Pattern(plan, WalkerConfig(), MASS, 0.0)
    k = 150
    for j in range(k):
        pattern.window(j)
    nxt = next(i for i, step in enumerate(plan) if step.t_begin > pattern.time(k))
    f = pattern.frame(plan[nxt].t_begin)
    pattern.apply(PlanChange(plan.shifted(nxt, 0.0, 0.03), frame=f, shift=np.array([0.0, 0.03])), k)
    for j in range(k, k + 50):
        window = pattern.window(j)  # fills the terms it needs
        sl = slice(j, j + pattern.N + 2)
        assert np.array_equal(window, pattern.body.body_reference(pattern.ref[sl], pattern.D[sl], pattern.S[sl]))
