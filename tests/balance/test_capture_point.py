"""Capture-point step adjustment on the LIPM: exact cancellation, recovery, limits, no crossing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from walker.balance.base import LipmEstimate, NoAdjustment, make_adjuster
from walker.balance.capture_point import CapturePointAdjuster, CapturePointParams, ramp_gain, step_offset
from walker.balance.dcm import DcmReference, propagate
from walker.balance.limits import StepLimits, TriggerThreshold
from walker.balance.lipm_testbed import largest_survived, straight_plan, walk_with_adjuster
from walker.errors import ConfigError

PRM = CapturePointParams()
OMEGA = PRM.omega
WIDE = StepLimits(max_dx=1.0, max_dy=1.0, min_width=0.0, max_width=1.0, max_length=1.0)


def _plan():
    return straight_plan(10, step_time=0.5, double_support=0.1, step_length=0.04)


def test_dcm_reference_is_the_bounded_solution_of_the_dcm_dynamics():
    ref = DcmReference(_plan(), OMEGA)
    rng = np.random.default_rng(0)
    h = 1e-6
    for t in rng.uniform(0.0, 6.0, size=200):
        d_fd = (ref.dcm(t + h) - ref.dcm(t - h)) / (2 * h)
        assert d_fd == pytest.approx(OMEGA * (ref.dcm(t) - ref.zmp(t)), abs=1e-6)
    # continuous across segment boundaries, and at rest on the last footstep after the plan
    for seg in ref.segments[:-1]:
        assert ref.dcm(seg.t1 - 1e-12) == pytest.approx(ref.dcm(seg.t1 + 1e-12), abs=1e-9)
    last = ref.plan[-1]
    assert ref.dcm(ref.plan.t_final) == pytest.approx([last.x, last.y])
    # a direct quadrature of omega * int exp(-omega (s - t)) p(s) ds agrees
    t = 1.234
    for axis in range(2):
        val, _ = quad(
            lambda s, a=axis: OMEGA * math.exp(-OMEGA * (s - t)) * ref.zmp(s)[a],
            t,
            30.0,
            points=[seg.t0 for seg in ref.segments if seg.t0 > t],
            limit=200,
        )
        assert ref.dcm(t)[axis] == pytest.approx(val, abs=1e-9)


def test_exact_propagation_matches_an_ode_solver():
    c0, v0 = np.array([0.01, -0.02]), np.array([0.1, 0.3])
    p0, rate = np.array([0.0, 0.05]), np.array([0.2, -0.4])

    def f(t, y):
        return [y[2], y[3], *(OMEGA**2 * (y[:2] - (p0 + rate * t)))]

    sol = solve_ivp(f, (0, 0.3), [*c0, *v0], rtol=1e-12, atol=1e-13)
    c1, v1 = propagate(c0, v0, p0, rate, 0.3, OMEGA)
    assert np.concatenate([c1, v1]) == pytest.approx(sol.y[:, -1], abs=1e-9)


def test_ramp_gain_is_the_dcm_weight_of_a_ramped_zmp_shift():
    for d in (0.0, 1e-9, 0.05, 0.1, 0.3):

        def ramp(s, d=d):
            return min(s / d, 1.0) if d > 0 else 1.0

        val, _ = quad(lambda s: OMEGA * math.exp(-OMEGA * s) * ramp(s), 0, 50, points=[d] if d > 0 else None)
        assert ramp_gain(OMEGA, d) == pytest.approx(val, rel=1e-8)
    assert step_offset(np.array([0.01, -0.02]), 0.2, 0.0, OMEGA) == pytest.approx(
        np.array([0.01, -0.02]) * math.exp(OMEGA * 0.2)
    )


def test_zero_dcm_error_gives_no_change():
    plan = _plan()
    ref = DcmReference(plan, OMEGA)
    adj = CapturePointAdjuster(CapturePointParams(trigger=TriggerThreshold(on=0.0)))
    for t in np.linspace(0.0, 5.9, 60):
        est = LipmEstimate(float(t), ref.dcm(t), np.zeros(2), ref.zmp(t))  # DCM = c + 0/omega = xi_ref
        assert adj.adjust(est, plan, plan) is None
    assert not step_offset(np.zeros(2), 0.3, 0.1, OMEGA).any()
    # an unpushed walk under the default threshold never adjusts
    r = walk_with_adjuster(plan, omega=OMEGA, t_end=5.5, adjuster=CapturePointAdjuster(PRM))
    assert r.adjustments == [] and r.plan is plan


def test_one_adjustment_cancels_the_dcm_error_exactly_in_the_lipm():
    """ZMP = reference ZMP exactly (no feedback): the error would grow as exp(omega t); after (CP-1) the
    motion is the reference motion of the shifted plan, to rounding."""
    prm = CapturePointParams(limits=WIDE, trigger=TriggerThreshold(on=1e-6))
    dv = np.array([0.05, -0.1])
    kw = dict(omega=OMEGA, t_end=5.5, push_time=1.8, push_dv=dv, k_dcm=0.0, saturate=False)
    free = walk_with_adjuster(_plan(), **kw)
    t_rel = free.t[-1] - 1.8
    assert free.dcm_error[-1] == pytest.approx(dv / OMEGA * math.exp(OMEGA * t_rel), rel=1e-6)
    fixed = walk_with_adjuster(_plan(), adjuster=CapturePointAdjuster(prm), **kw)
    assert len(fixed.adjustments) == 1
    t_adj, adj = fixed.adjustments[0]
    assert t_adj == pytest.approx(1.8)
    # the next footstep (index 4 lands at 2.0 s) takes all of it: e exp(omega T) / kappa(d)
    expected = dv / OMEGA * math.exp(OMEGA * 0.2) / ramp_gain(OMEGA, 0.1)
    assert adj.steps[0].index == 4 and adj.steps[0].applied == pytest.approx(tuple(expected), rel=1e-12)
    after = fixed.dcm_error[(fixed.t >= 1.8) & (fixed.t <= 2.6)]
    assert np.abs(after).max() < 1e-12
    # later, rounding (1e-17) is amplified by exp(omega * 3.7 s) ~ 1e10, still 1e-14 of the free error
    assert np.abs(fixed.dcm_error[-1]).max() < 1e-14 * np.abs(free.dcm_error[-1]).max()
    # without the double-support correction the step is too short and the residual error diverges
    short = _OneShot(
        CapturePointAdjuster(
            CapturePointParams(limits=WIDE, trigger=TriggerThreshold(on=1e-6), double_support_correction=False)
        ),
        at=1.8,
    )
    res = walk_with_adjuster(_plan(), adjuster=short, **kw)
    assert len(res.adjustments) == 1 and res.max_error > 1.0
    exact = walk_with_adjuster(_plan(), adjuster=_OneShot(CapturePointAdjuster(prm), at=1.8), **kw)
    assert np.abs(exact.dcm_error[exact.t <= 2.6]).max() < 1e-12


class _OneShot:
    """Lets the wrapped adjuster act at one tick only (no later re-correction)."""

    name = "one_shot"

    def __init__(self, inner, at):
        self.inner, self.at = inner, at

    def adjust(self, est, plan, nominal):
        return self.inner.adjust(est, plan, nominal) if abs(est.t - self.at) < 1e-9 else None


def _check_limits(plan, nominal, lim, tol=1e-9):
    for i in range(1, len(plan)):
        a, b, na, nb = plan[i - 1], plan[i], nominal[i - 1], nominal[i]
        r = np.array([b.x - a.x, b.y - a.y])
        r_nom = np.array([nb.x - na.x, nb.y - na.y])
        assert np.all(np.abs(r - r_nom) <= [lim.max_dx + tol, lim.max_dy + tol])
        lo, hi = lim.lateral_bounds(b.side)
        assert lo - tol <= r[1] <= hi + tol and abs(r[0]) <= lim.max_length + tol


@pytest.mark.parametrize("dv", [(0.0, -0.3), (-0.36, 0.0)])
def test_pushed_walk_recovers_only_with_the_adjusted_step(dv):
    """Ankle feedback saturated at the Nao sole: the push exceeds what the ZMP alone can absorb."""
    plan = _plan()
    kw = dict(omega=OMEGA, t_end=5.5, push_time=1.8, push_dv=dv)
    none = walk_with_adjuster(plan, **kw)
    cp = walk_with_adjuster(plan, adjuster=make_adjuster("capture_point"), **kw)
    assert none.max_error > 1.0  # diverged: the LIPM falls
    assert cp.max_error < 0.06 and np.abs(cp.dcm_error[-1]).max() < 1e-3
    _check_limits(cp.plan, plan, PRM.limits)
    moved = [i for i in range(len(plan)) if (cp.plan[i].x, cp.plan[i].y) != (plan[i].x, plan[i].y)]
    assert moved and moved[0] == 4  # the first footstep to land after the push


def test_inward_push_is_clipped_at_the_no_crossing_margin_and_finished_by_the_next_step():
    """Left support, push to the left: the right foot may not cross; the left foot after it steps out."""
    plan = _plan()
    lim = PRM.limits
    cp = walk_with_adjuster(
        plan, omega=OMEGA, t_end=5.5, push_time=1.8, push_dv=(0.0, 0.3), adjuster=CapturePointAdjuster(PRM)
    )
    assert plan[4].side == "right"
    assert cp.plan[4].y - cp.plan[3].y == pytest.approx(-lim.min_width)  # exactly at the margin
    assert any(a.was_clipped for _, a in cp.adjustments)
    assert any(abs(a.unapplied[1]) > 0 for _, a in cp.adjustments)
    assert cp.plan[5].y - cp.plan[4].y - (plan[5].y - plan[4].y) == pytest.approx(lim.max_dy)  # steps out
    # nothing piles up on later footsteps: they keep their step vectors
    assert all(cp.plan[i].y - cp.plan[5].y == pytest.approx(plan[i].y - plan[5].y) for i in range(5, 12))
    assert cp.max_error < 0.05 and np.abs(cp.dcm_error[-1]).max() < 1e-3
    _check_limits(cp.plan, plan, lim)


def test_capture_point_is_deterministic():
    kw = dict(omega=OMEGA, t_end=4.0, push_time=1.3, push_dv=(0.2, -0.25))
    a = walk_with_adjuster(_plan(), adjuster=CapturePointAdjuster(PRM), **kw)
    b = walk_with_adjuster(_plan(), adjuster=CapturePointAdjuster(PRM), **kw)
    assert a.plan == b.plan and np.array_equal(a.dcm_error, b.dcm_error)


def test_parameter_errors():
    with pytest.raises(ConfigError, match=r"com_height = 0 m is out of range; valid range is \(0, inf\) m"):
        CapturePointParams(com_height=0)
    with pytest.raises(ConfigError, match=r"balance = 'mcp' is not a valid choice; valid choices: 'none'"):
        make_adjuster("mcp")
    with pytest.raises(TypeError):
        make_adjuster("capture_point", com_hieght=0.26)
    with pytest.raises(ConfigError, match="balance 'none' takes no parameters"):
        make_adjuster("none", com_height=0.26)


def test_largest_survived_bisects_a_monotone_predicate():
    calls = []

    def ok(v):
        calls.append(v)
        return v <= 0.7316

    assert largest_survived(ok, hi=2.0, iterations=14) == pytest.approx(0.7316, abs=2.0 / 2**14)
    assert largest_survived(lambda v: False) == 0.0 and largest_survived(lambda v: True, hi=3.0) == 3.0
    # on the testbed: the capture point survives a larger outward push than no adjustment
    plan = _plan()

    def survives(make):
        return lambda dv: (
            walk_with_adjuster(
                plan, omega=OMEGA, t_end=3.5, push_time=1.8, push_dv=(0.0, -dv), adjuster=make()
            ).max_error
            < 0.5
        )

    none = largest_survived(survives(NoAdjustment), hi=1.0, iterations=6)
    cp = largest_survived(survives(lambda: CapturePointAdjuster(PRM)), hi=1.0, iterations=6)
    assert 0.2 < none < cp
