"""The baselines on the MuJoCo walker: capture_point and mpc walk unpushed, MPC footsteps within the limits,
zero DCM error leaves the walker's plan alone, the configuration errors name the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from walker.balance.capture_point_strategy import CapturePointStrategy, reference_dcm
from walker.balance.limits import TriggerThreshold
from walker.balance.strategies import make_strategy, step_limits
from walker.errors import ConfigError
from walker.experiments.run import run_scenario
from walker.experiments.scenario import STRATEGIES, load_scenario

UNPUSHED = {"push.force": 0.0, "duration": 4.0}


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_baseline_walks_unpushed_without_a_fall(strategy):
    # 4 s: standing, the weight transfer and the first two steps (the broken variants fell at 3.3-6 s)
    out = run_scenario(load_scenario("paper-push").with_params({**UNPUSHED, "balance.strategy": strategy}))
    assert out.status == "recovered", out.reason
    assert out.metrics["steps"] >= 2
    if strategy == "capture_point":
        assert out.events == []  # the unpushed walk's DCM error stays under the trigger: no step moved


def test_mpc_path_logs_finite_values_and_its_footsteps_respect_the_limits():
    sc = load_scenario("paper-push").with_params({**UNPUSHED, "balance.strategy": "mpc", "duration": 5.0})
    out = run_scenario(sc)
    assert out.status == "recovered", out.reason
    for key in ("zmp_ref_x", "zmp_ref_y", "com_ref_x", "com_ref_y", "obs_zmp_x", "obs_zmp_y"):
        assert np.all(np.isfinite(out.columns[key])), key
    # the logged reference is the MPC's ZMP of the robot's time, committed one tick earlier (both columns are
    # logged at the robot's time, servo_lead_frames behind the pattern): it equals the model ZMP of that tick up to
    # the observer's correction, which is small (Ro = 100)
    n = 1
    assert np.max(np.abs(out.columns["zmp_ref_y"][n:] - out.columns["obs_zmp_y"][:-n])) < 0.01
    lim = step_limits(sc.balance)
    nominal = sc.plan(*[tuple(p) for p in _standing_soles()])
    steps = out.plan.steps
    # footsteps landing after the run's end were never in the MPC's horizon; an early touch-down shifts them
    # with the landed foot (WalkingController._follow_landing), so they can differ from the nominal plan too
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
    from walker.control import nao_like_setup

    soles = nao_like_setup("nao_like").sole_positions()
    return soles["left"][:2], soles["right"][:2]


def _controller_at(k: int):
    """A walker controller (no MuJoCo) advanced to tick ``k`` by hand: only its clock, plan and reference."""
    from walker.control import WalkingController, nao_like_setup

    setup = nao_like_setup("nao_like")
    soles = setup.sole_positions()
    sc = load_scenario("paper-push")
    plan = sc.plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    c = WalkingController(setup, plan, sc.walker)
    c.k = k
    return c


def _strategy(on: float, signal: str = "observer") -> CapturePointStrategy:
    b = load_scenario("paper-push").balance
    return CapturePointStrategy(step_limits(b), TriggerThreshold(on=on, off=on), b.freeze_before_touchdown, signal)


class _Measured:
    """The estimator's output as the capture point reads it (measured CoM and CoM velocity)."""

    def __init__(self, com, vel):
        self.com, self.com_velocity = np.array([*com, 0.26]), np.array([*vel, 0.0])


def test_zero_dcm_error_leaves_the_walkers_plan_and_reference_unchanged():
    k = 260  # 2.6 s: left single support, the next footstep (right) lands at 3.3 s
    c = _controller_at(k)
    omega = c.lipm.omega
    xi_ref = reference_dcm(c.ref, omega, c.dt)[k]
    c.x_hat = np.array([xi_ref - np.array([0.02, -0.1]) / omega, [0.02, -0.1], c.ref[k]])
    strat = _strategy(on=0.0)  # no threshold: the zero comes from the error, not from the trigger
    plan, ref = c.plan, c.ref.copy()
    assert np.allclose(strat.dcm_error(c), 0.0, atol=1e-15)
    strat.update(c, k - 1, np.ones((3, 2)), np.zeros((2, 2)))
    assert c.plan is plan and np.array_equal(c.ref, ref) and strat.events == []
    # the measured signal: the estimator's DCM compared with the reference d frames back
    xi_old = reference_dcm(c.ref, omega, c.dt)[k - c.delay]
    c.estimate = _Measured(xi_old - np.array([0.03, 0.05]) / omega, (0.03, 0.05))
    strat = _strategy(on=0.0, signal="measured")
    assert np.allclose(strat.dcm_error(c), 0.0, atol=1e-15)
    strat.update(c, k - 1, np.ones((3, 2)), np.zeros((2, 2)))
    assert c.plan is plan and np.array_equal(c.ref, ref) and strat.events == []
    c.estimate = _Measured(xi_old + np.array([0.0, 0.01]), (0.0, 0.0))  # 1 cm, 3 frames old: grows by e^(w d dt)
    assert strat.dcm_error(c)[1] == pytest.approx(0.01 * math.exp(omega * c.delay * c.dt))


def test_dcm_error_moves_the_next_footstep_by_cp1_within_the_limits():
    k = 290
    c = _controller_at(k)
    omega = c.lipm.omega
    xi_ref = reference_dcm(c.ref, omega, c.dt)[k]
    err = np.array([0.0, -0.001])  # 1 mm to the right
    c.x_hat = np.array([xi_ref + err, [0.0, 0.0], c.ref[k]])
    nxt = c.plan.index_at(c.time(k)) + 1
    before = c.plan[nxt]
    ref_before = c.ref.copy()
    _strategy(on=0.0).update(c, k - 1, np.ones((3, 2)), np.zeros((2, 2)))
    after = c.plan[nxt]
    t_rem = before.t_begin - c.time(k)
    kappa = -math.expm1(-omega * before.double_support) / (omega * before.double_support)
    expected = err[1] * math.exp(omega * t_rem) / kappa
    assert expected < -0.01  # the case is meaningful: a 1 mm error asks for a centimetre step
    assert after.y - before.y == pytest.approx(max(expected, -0.05), abs=1e-9)  # max_dy = 5 cm
    assert after.x == pytest.approx(before.x, abs=1e-12)
    # the reference does not jump now; it follows the moved foot once that carries the weight
    assert np.array_equal(c.ref[: k + 1], ref_before[: k + 1])
    single = round(after.t_single / c.dt) + 1
    assert c.ref[single, 1] - ref_before[single, 1] == pytest.approx(after.y - before.y, abs=1e-9)


def test_balance_config_errors_name_the_field_and_the_range():
    sc = load_scenario("paper-push")
    with pytest.raises(ConfigError, match=r"balance.mpc_solver"):
        sc.with_params({"balance.mpc_solver": "cvxopt"})
    with pytest.raises(ConfigError, match=r"balance.dcm_release.*0.025"):
        sc.with_params({"balance.dcm_release": 0.03})
    with pytest.raises(ConfigError, match=r"balance.dcm_signal"):
        sc.with_params({"balance.dcm_signal": "imu"})
    with pytest.raises(ConfigError, match=r"balance.mpc_horizon"):
        sc.with_params({"balance.mpc_horizon": 1})
    assert make_strategy(sc.with_params({"balance.strategy": "mpc"})).mpc.velocity_command.shape == (2,)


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


def test_the_mpc_pattern_switches_the_walkers_plan_with_its_feet_and_feet_terms():
    from types import SimpleNamespace

    from walker.balance.mpc_walker import MpcWalkerPattern
    from walker.control.foot_masses import feet_samples

    c = _controller_at(150)
    c._ensure_terms(c.k + c.N + 4)
    nxt = next(i for i, step in enumerate(c.plan) if step.t_begin > c.time(c.k))
    moved = c.plan.shifted(nxt, 0.02, -0.01)
    chosen = SimpleNamespace(plan=moved, zmp=c.x_hat[2].copy(), solve_time_s=0.0)
    mpc = SimpleNamespace(step=lambda estimate, plan: chosen, velocity_command=None)
    u = MpcWalkerPattern(mpc, (0.05, 0.0)).control(c, c.k)  # type: ignore[arg-type]
    assert np.array_equal(u, np.zeros(2))  # the MPC's ZMP where the model's is: no ZMP rate
    assert c.plan is moved and c.feet.plan is moved
    window = slice(c.k - c.delay - 2, c.k + c.N + 4)
    expected = feet_samples(moved, c.t0, c.dt, len(c.ref), c.config.step_height)
    assert c._valid >= window.stop and np.array_equal(c.samples[window], expected[window])
