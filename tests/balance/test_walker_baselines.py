"""The baselines on the MuJoCo walker: capture_point and mpc walk unpushed, MPC footsteps within the limits,
zero DCM error leaves the walker's plan alone, the configuration errors name the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from walker.balance import STRATEGIES, PlanChange, StrategyContext, build_strategy
from walker.balance.capture_point import CapturePointParams, CapturePointStrategy
from walker.balance.dcm import reference_dcm
from walker.control.lipm_walker import LipmWalker
from walker.errors import ConfigError
from walker.experiments.run import run_scenario
from walker.experiments.scenario import load_scenario
from walker.lipm import Correction, LipmParams

UNPUSHED = {"push.force": 0.0, "duration": 4.0}


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_baseline_walks_unpushed_without_a_fall(strategy):
    # 4 s: standing, the weight transfer and the first two steps (the broken variants fell at 3.3-6 s)
    out = run_scenario(load_scenario("paper-push").with_params({**UNPUSHED, "balance.strategy": strategy}))
    assert out.status == "completed", out.reason
    assert out.metrics["steps"] >= 2
    if strategy == "capture_point":
        assert out.events == []  # the unpushed walk's DCM error stays under the trigger: no step moved


def test_mpc_path_logs_finite_values_and_its_footsteps_respect_the_limits():
    sc = load_scenario("paper-push").with_params({**UNPUSHED, "balance.strategy": "mpc", "duration": 5.0})
    out = run_scenario(sc)
    assert out.status == "completed", out.reason
    for key in ("zmp_ref_x", "zmp_ref_y", "com_ref_x", "com_ref_y", "obs_zmp_x", "obs_zmp_y"):
        assert np.all(np.isfinite(out.columns[key])), key
    # the logged reference is the MPC's ZMP of the robot's time, committed one tick earlier (both columns are
    # logged at the robot's time, servo_lead_frames behind the pattern): it equals the model ZMP of that tick up to
    # the observer's correction, which is small (Ro = 100)
    n = 1
    assert np.max(np.abs(out.columns["zmp_ref_y"][n:] - out.columns["obs_zmp_y"][:-n])) < 0.01
    lim = sc.balance.limits
    nominal = sc.plan(*[tuple(p) for p in _standing_soles()])
    steps = out.plan.steps
    # footsteps landing after the run's end were never in the MPC's horizon; an early touch-down shifts them
    # with the landed foot (Pattern.touch_down), so they can differ from the nominal plan too
    moved = [
        i
        for i, (a, b) in enumerate(zip(steps, nominal.steps, strict=True))
        if (a.x, a.y) != (b.x, b.y) and a.t_begin < sc.duration
    ]
    assert moved and min(moved) >= 2, "the MPC chooses footsteps (never the standing feet)"
    for i in moved:
        stance, step = steps[i - 1], steps[i]
        dx, dy = step.x - stance.x, step.y - stance.y
        assert abs(dx) <= lim.max_length + 1e-6, (i, dx)
        lo, hi = lim.lateral_bounds(step.side)
        assert lo - 1e-6 <= dy <= hi + 1e-6, (i, step.side, dy)
    assert out.events[0]["infeasible_ticks"] == 0


def _standing_soles():
    from walker.robots import load_robot

    soles = load_robot("nao_like").setup.sole_positions()
    return soles["left"][:2], soles["right"][:2]


def _walker_at(k: int) -> LipmWalker:
    """The walker's LIPM half (no MuJoCo) advanced to frame ``k`` by hand: only its clock, plan and reference."""
    from walker.robots import load_robot

    setup = load_robot("nao_like").setup
    soles = setup.sole_positions()
    sc = load_scenario("paper-push")
    plan = sc.plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    w = LipmWalker(plan, sc.walker, setup.kinematics.mass, setup.com())
    w.k = k
    return w


def _strategy(on: float, signal: str = "observer") -> CapturePointStrategy:
    b = load_scenario("paper-push").balance
    return CapturePointStrategy(CapturePointParams(threshold=on, release=on, signal=signal), b.limits)


class _Measured:
    """The estimator's output as the capture point reads it (measured CoM and CoM velocity)."""

    def __init__(self, com, vel):
        self.com, self.com_velocity = np.array([*com, 0.26]), np.array([*vel, 0.0])


def _view(w: LipmWalker, estimate=None):
    delta = np.array([[1e-3, 0.0], [0.0, 0.0]])  # a measurement arrived (its size is not what is tested)
    return w.view(Correction(delta, np.ones((3, 2)), np.ones((3, 2)), w.k - 1), estimate)


def test_zero_dcm_error_leaves_the_walkers_plan_unchanged():
    k = 260  # 2.6 s: left single support, the next footstep (right) lands at 3.3 s
    w = _walker_at(k)
    ref = w.pattern.ref
    omega = w.lipm.omega
    xi_ref = reference_dcm(ref, omega, w.dt)[k]
    w.observer.x_hat = np.array([xi_ref - np.array([0.02, -0.1]) / omega, [0.02, -0.1], ref[k]])
    strat = _strategy(on=0.0)  # no threshold: the zero comes from the error, not from the trigger
    assert np.allclose(strat.dcm_error(_view(w)), 0.0, atol=1e-15)
    assert strat.decide(_view(w)) is None and strat.events == []
    # the measured signal: the estimator's DCM compared with the reference d frames back
    xi_old = reference_dcm(ref, omega, w.dt)[k - w.delay]
    strat = _strategy(on=0.0, signal="measured")
    est = _Measured(xi_old - np.array([0.03, 0.05]) / omega, (0.03, 0.05))
    assert np.allclose(strat.dcm_error(_view(w, est)), 0.0, atol=1e-15)
    assert strat.decide(_view(w, est)) is None and strat.events == []
    est = _Measured(xi_old + np.array([0.0, 0.01]), (0.0, 0.0))  # 1 cm, 3 frames old: grows by e^(w d dt)
    assert strat.dcm_error(_view(w, est))[1] == pytest.approx(0.01 * math.exp(omega * w.delay * w.dt))


def test_dcm_error_moves_the_next_footstep_by_cp1_within_the_limits():
    k = 290
    w = _walker_at(k)
    ref = w.pattern.ref
    omega = w.lipm.omega
    xi_ref = reference_dcm(ref, omega, w.dt)[k]
    err = np.array([0.0, -0.001])  # 1 mm to the right
    w.observer.x_hat = np.array([xi_ref + err, [0.0, 0.0], ref[k]])
    plan = w.plan
    nxt = plan.index_at(w.pattern.time(k)) + 1
    before = plan[nxt]
    change = _strategy(on=0.0).decide(_view(w))
    assert isinstance(change, PlanChange) and change.shift is None  # the reference follows the moved plan
    after = change.plan[nxt]
    t_rem = before.t_begin - w.pattern.time(k)
    kappa = -math.expm1(-omega * before.double_support) / (omega * before.double_support)
    expected = err[1] * math.exp(omega * t_rem) / kappa
    assert expected < -0.01  # the case is meaningful: a 1 mm error asks for a centimetre step
    assert after.y - before.y == pytest.approx(max(expected, -0.05), abs=1e-9)  # max_dy = 5 cm
    assert after.x == pytest.approx(before.x, abs=1e-12)
    # the reference does not jump now; it follows the moved foot once that carries the weight
    ref_before = ref.copy()
    w.pattern.apply(change, k)
    assert np.array_equal(w.pattern.ref[: k + 1], ref_before[: k + 1])
    single = round(after.t_single / w.dt) + 1
    assert w.pattern.ref[single, 1] - ref_before[single, 1] == pytest.approx(after.y - before.y, abs=1e-9)


def test_balance_config_errors_name_the_field_and_the_range():
    sc = load_scenario("paper-push")
    with pytest.raises(ConfigError, match=r"balance.mpc.solver = 'cvxopt' is not a valid choice"):
        sc.with_params({"balance.mpc.solver": "cvxopt"})
    with pytest.raises(ConfigError, match=r"balance.capture_point.release = 0.03 m is out of range.*0.025"):
        sc.with_params({"balance.capture_point.release": 0.03})
    with pytest.raises(ConfigError, match=r"balance.capture_point.signal"):
        sc.with_params({"balance.capture_point.signal": "imu"})
    with pytest.raises(ConfigError, match=r"balance.mpc.horizon = 1 samples is out of range"):
        sc.with_params({"balance.mpc.horizon": 1})
    mpc = sc.with_params({"balance.strategy": "mpc"}).balance
    assert build_strategy(mpc, StrategyContext(LipmParams())).mpc.velocity_command.shape == (2,)  # type: ignore


def test_walker_push_cli_runs_the_mpc_and_names_the_variant(tmp_path):
    import json

    from walker.cli.main import main

    out = tmp_path / "push"
    assert (
        main(
            [
                "push",
                "--scenario",
                "paper-push",
                "--force",
                "40",
                "--run-duration",
                "3",
                "--at",
                "2.5",
                "--balance",
                "mpc",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary) == ["mpc"] and summary["mpc"]["status"] == "recovered"
    assert summary["mpc"]["step_modifications"][0]["infeasible_ticks"] == 0


def test_the_mpc_pattern_hands_the_walker_its_footsteps_as_a_plan_change():
    from types import SimpleNamespace

    from walker.balance.mpc import MpcPattern

    w = _walker_at(150)
    nxt = next(i for i, step in enumerate(w.plan) if step.t_begin > w.pattern.time(w.k))
    moved = w.plan.shifted(nxt, 0.02, -0.01)
    mpc = SimpleNamespace(step=lambda t, x, plan: (x[2].copy(), moved), velocity_command=None)
    u, change = MpcPattern(mpc, (0.05, 0.0)).control(_view(w))  # type: ignore[arg-type]
    assert np.array_equal(u, np.zeros(2))  # the MPC's ZMP where the model's is: no ZMP rate
    assert isinstance(change, PlanChange) and change.plan is moved and not np.any(change.shift)
    w.pattern.apply(change, w.k)
    assert w.plan is moved and w.pattern.feet.plan is moved
