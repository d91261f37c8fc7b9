"""The one DCM and the capture-point step adjustment: the bounded DCM of a reference, CP-1's cancellation, the
strategy on the 3D-LIPM plant (recovery, limits, no crossing, determinism)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from walker.balance.capture_point import CapturePointParams, ramp_gain, step_offset
from walker.balance.dcm import reference_dcm
from walker.control import WalkerConfig
from walker.control.pattern import Pattern
from walker.errors import ConfigError
from walker.experiments.run import run_scenario
from walker.experiments.scenario import Scenario, load_scenario
from walker.robots import load_robot

OMEGA = math.sqrt(9.81 / 0.26)
DT = 0.01


def test_the_reference_dcm_is_the_bounded_solution_of_the_dcm_dynamics():
    rng = np.random.default_rng(0)
    ref = np.repeat(rng.normal(0.0, 0.05, (40, 2)), 10, axis=0)  # held over each frame, steps every 10 frames
    xi = reference_dcm(ref, OMEGA, DT)
    a = math.exp(-OMEGA * DT)
    np.testing.assert_allclose(xi[:-1], a * xi[1:] + (1 - a) * ref[:-1], atol=1e-15)  # frame by frame, exact
    np.testing.assert_allclose(xi[-1], ref[-1], atol=1e-15)  # at rest on the last value
    # the integral omega int exp(-omega (s - t)) p(s) ds of the held reference, by quadrature
    k = 123
    for axis in range(2):

        def p(s: float, axis: int = axis) -> float:
            return float(ref[min(int(s / DT), len(ref) - 1), axis])

        val, _ = quad(
            lambda s: OMEGA * math.exp(-OMEGA * (s - k * DT)) * p(s),
            k * DT,
            40.0,
            limit=800,
            points=[j * DT for j in range(k, len(ref))][:400],
        )
        assert xi[k, axis] == pytest.approx(val, abs=1e-7)


def test_ramp_gain_is_the_dcm_weight_of_a_ramped_zmp_shift():
    for d in (0.0, 1e-9, 0.05, 0.1, 0.3):

        def ramp(s: float, d: float = d) -> float:
            return min(s / d, 1.0) if d > 0 else 1.0

        val, _ = quad(lambda s: OMEGA * math.exp(-OMEGA * s) * ramp(s), 0, 50, points=[d] if d > 0 else None)
        assert ramp_gain(OMEGA, d) == pytest.approx(val, rel=1e-8)
    assert step_offset(np.array([0.01, -0.02]), 0.2, 0.0, OMEGA) == pytest.approx(
        np.array([0.01, -0.02]) * math.exp(OMEGA * 0.2)
    )
    assert not step_offset(np.zeros(2), 0.3, 0.1, OMEGA).any()


def test_cp1_moves_the_reference_dcm_by_the_dcm_error():
    """Moving the next footstep (and all later ones) by CP-1 raises the reference DCM now by the DCM error: the
    motion becomes the reference motion of the moved plan (to the reference's sampling at 10 ms)."""
    setup = load_robot("nao_like").setup
    soles = setup.sole_positions()
    plan = Scenario(duration=9.0).plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    config = WalkerConfig()
    old = Pattern(plan, config, setup.kinematics.mass, 0.0)
    nxt = 4
    k = old.frame(plan[nxt].t_begin) - 25
    error = np.array([0.006, -0.004])
    offset = step_offset(error, plan[nxt].t_begin - old.time(k), plan[nxt].double_support, OMEGA)
    moved = Pattern(plan.shifted(nxt, *offset), config, setup.kinematics.mass, 0.0)
    moved.shape = old.shape
    new_ref = moved._reference_of(moved.plan)
    jump = reference_dcm(new_ref, OMEGA, DT)[k] - reference_dcm(old.ref, OMEGA, DT)[k]
    # the reference is sampled at the frames and held over each: a ramp's DCM lags half a frame, exp(-omega dt / 2)
    np.testing.assert_allclose(jump, error * math.exp(-OMEGA * DT / 2), rtol=0.005)


def _lipm_push(strategy: str, force: float, direction: float, **params: object):
    base = load_scenario("largest-push").with_params(
        {
            "sim.plant": "lipm",
            "walker.servo_lead_frames": 0,
            "balance.strategy": strategy,
            "push.force": force,
            "push.direction": direction,
            "duration": 5.0,
            **params,
        }
    )
    return run_scenario(base)


def _check_limits(plan, nominal, lim, tol=1e-9):
    for i in range(1, len(plan)):
        a, b, na, nb = plan[i - 1], plan[i], nominal[i - 1], nominal[i]
        r = np.array([b.x - a.x, b.y - a.y])
        r_nom = np.array([nb.x - na.x, nb.y - na.y])
        assert np.all(np.abs(r - r_nom) <= [lim.max_dx + tol, lim.max_dy + tol])
        lo, hi = lim.lateral_bounds(b.side)
        assert lo - tol <= r[1] <= hi + tol and abs(r[0]) <= lim.max_length + tol


def test_on_the_lipm_the_capture_point_steps_along_the_push_within_the_limits():
    cp = _lipm_push("capture_point", 140.0, 0.0)
    assert cp.status == "recovered", cp.reason
    soles = load_robot("nao_like").setup.sole_positions()
    nominal = (
        load_scenario("largest-push")
        .with_params({"duration": 5.0})
        .plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    )
    moved = [i for i in range(len(cp.plan)) if (cp.plan[i].x, cp.plan[i].y) != (nominal[i].x, nominal[i].y)]
    assert moved, "the capture point moved no footstep"
    assert cp.plan[moved[0]].x > nominal[moved[0]].x  # forward, with the push
    _check_limits(cp.plan, nominal, cp.scenario.balance.limits)
    again = _lipm_push("capture_point", 140.0, 0.0)
    assert again.plan == cp.plan and np.array_equal(again.columns["com_true_x"], cp.columns["com_true_x"])


def test_an_inward_step_stops_at_the_no_crossing_margin():
    # a push to the left during a left single support: the right foot may not cross over
    cp = _lipm_push("capture_point", 60.0, 90.0)
    lim = cp.scenario.balance.limits
    plan = cp.plan
    for i in range(2, len(plan)):
        if plan[i].side == "right":
            assert plan[i].y - plan[i - 1].y <= -lim.min_width + 1e-9


def test_parameter_errors_name_the_field():
    with pytest.raises(ConfigError, match=r"balance.capture_point.threshold = -0.1 m is out of range"):
        CapturePointParams(threshold=-0.1)
    with pytest.raises(ConfigError, match=r"balance.capture_point.signal = 'guess' is not a valid choice"):
        CapturePointParams(signal="guess")


def test_on_the_lipm_a_forward_push_the_walker_alone_cannot_take_is_recovered_with_the_capture_point():
    none, cp = _lipm_push("none", 220.0, 0.0), _lipm_push("capture_point", 220.0, 0.0)
    assert none.status == "fell" and cp.status == "recovered", (none.reason, cp.reason)
