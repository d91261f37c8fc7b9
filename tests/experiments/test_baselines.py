"""The comparison's bookkeeping (no MuJoCo): tick timing delegates and measures, goals are judged honestly."""

from __future__ import annotations

import time

import numpy as np
import pytest

from walker.experiments.baselines import StrategyResult, TickTimer, goals, markdown


class _Hook:
    def __init__(self):
        self.calls = 0
        self.events = ["kept"]

    def decide(self, view):
        self.calls += 1
        time.sleep(0.002)
        return None


class _LipmWalker:
    def __init__(self):
        self.strategy, self.law, self.x_hat = _Hook(), None, 0.0

    def plan_frame(self, record):
        self.strategy.decide(record)
        time.sleep(0.001)  # the preview law
        self.x_hat += 1.0
        return self.x_hat


class _Controller:
    def __init__(self):
        self.lipm_walker = _LipmWalker()

    def step(self, record):
        time.sleep(0.001)  # the estimator
        self.lipm_walker.plan_frame(record)
        time.sleep(0.001)  # the IK
        return record * 2


def test_tick_timer_delegates_and_times_the_tick_and_its_balance_part():
    c = _Controller()
    hook = c.lipm_walker.strategy
    timer = TickTimer()
    stepper = timer(c)
    assert [stepper.step(i) for i in range(5)] == [0, 2, 4, 6, 8]
    assert hook.calls == 5 and c.lipm_walker.strategy.events == ["kept"]  # other attributes pass through
    assert len(timer.tick_s) == len(timer.balance_s) == len(timer.control_s) == 5
    assert all(b >= 0.002 for b in timer.balance_s)
    # the LIPM half holds the strategy and the preview law, not the estimator or the IK
    spans = zip(timer.balance_s, timer.control_s, timer.tick_s, strict=True)
    assert all(b + 0.001 <= span < t - 0.002 for b, span, t in spans)
    assert c.lipm_walker.x_hat == 5.0
    med, p99 = TickTimer.stats(timer.balance_s)
    assert 2000 <= med <= p99
    assert np.isnan(TickTimer.stats([])[0])


def test_tick_timer_times_the_lipm_half_of_every_tick_of_the_walker():
    from walker.control import WalkingController
    from walker.gait import WalkCommand
    from walker.plant import KinematicPlant, run_kinematic, walker_config
    from walker.robots import load_robot

    setup = load_robot("nao_like").setup
    plan = setup.plan_walk(WalkCommand(speed_x=0.05, step_duration=0.5), 2.6, t_start=0.2)
    for foot_mass in (1.2, 0.0):
        config = walker_config(foot_mass=foot_mass)
        timer = TickTimer(no_op_hook=True)
        controller = timer(WalkingController(setup, plan, config))
        run_kinematic(controller, KinematicPlant(setup, config.control_dt), 0.5)
        assert len(timer.tick_s) == len(timer.control_s) == len(timer.balance_s) == 50, foot_mass
        assert all(0.0 < span < tick for span, tick in zip(timer.control_s, timer.tick_s, strict=True))


def _result(name, lateral, balance_us, tick_us, control_us=None):
    control_us = balance_us + 20.0 if control_us is None else control_us
    return StrategyResult(
        name,
        {"lat": lateral},
        {"lat": lateral + 0.1},
        "recovered",
        0.05,
        2.0,
        (balance_us, 2 * balance_us),
        (control_us, 3 * control_us),
        (tick_us, 2 * tick_us),
        0.3,
    )


def test_goals_state_met_and_missed_with_the_numbers():
    rows = [
        _result("none", 1.0, float("nan"), 500.0, control_us=20.0),
        _result("lunge", 0.95, 2.0, 510.0),
        _result("mpc", 1.2, 300.0, 900.0, control_us=300.0),
    ]
    lines = goals(rows, ["lat"])
    assert "missed: lunge 0.95 N s, best 1.20 N s (mpc)" in lines[0]  # 0.95 < 0.9 x 1.2
    assert "own hook" in lines[1] and "met: 150.0x median (2.0 vs 300 us), 150.0x p99 (4 vs 600 us" in lines[1]
    assert "tick steps 3-5" in lines[2] and "lunge 22 vs MPC 300 us median (lunge 13.6x cheaper)" in lines[2]
    assert (
        "66 vs 900 us p99 (lunge 13.6x cheaper;" in lines[2] and "510 vs 900 us median (lunge 1.8x cheaper)" in lines[2]
    )
    dear = [rows[0], _result("lunge", 0.95, 2.0, 510.0, control_us=400.0), rows[2]]
    assert "lunge 400 vs MPC 300 us median (lunge 1.3x dearer)" in goals(dear, ["lat"])[2]
    # net of the timer's own cost: 2.0 - 0.5 us vs 300 - 0.5 us; the ratio as timed beside it
    net = goals(rows, ["lat"], timer_overhead_us=0.5)[1]
    assert "met: 199.7x median net of the timer's 0.5 us (1.5 vs 300 us; as timed 150.0x, 2.0 vs 300 us)" in net
    slow = [rows[0], rows[1], _result("mpc", 1.2, 180.0, 900.0, control_us=180.0)]
    assert "met: 119.7x median net" in goals(slow, ["lat"], timer_overhead_us=0.5)[1]
    assert "missed: 90.0x median (2.0 vs 180 us)" in goals(slow, ["lat"])[1]  # as timed, without calibration
    # a hook no dearer than the timer cannot be resolved net of it: judged as timed
    assert "missed: 90.0x median (2.0 vs 180 us)" in goals(slow, ["lat"], timer_overhead_us=2.5)[1]
    rows[2] = _result("mpc", 1.0, 150.0, 900.0, control_us=150.0)
    lines = goals(rows, ["lat"])
    assert "met: lunge 0.95 N s, best 1.00 N s" in lines[0] and "missed: 75.0x median" in lines[1]
    # a lunge variant gets both goals too (impulse lines first, then the cost lines), the like-for-like line once
    variant = [*rows, _result("lunge (stance share)", 1.1, 1.0, 505.0)]
    lines = goals(variant, ["lat"])
    assert "missed: lunge 0.95 N s, best 1.10 N s (lunge (stance share))" in lines[0]
    assert "lunge (stance share) within 10 %" in lines[1] and "met: lunge (stance share) 1.10 N s" in lines[1]
    assert "lunge tick cost" in lines[2] and "missed: 75.0x" in lines[2] and "tick steps 3-5" in lines[3]
    assert "lunge (stance share) tick cost" in lines[4] and "met: 150.0x median (1.0 vs 150 us)" in lines[4]
    assert len(lines) == 5
    md = markdown(
        rows,
        0.5,
        {
            "gait": "g",
            "scenario": "s",
            "base": {"a": 1},
            "directions": {"lat": 270.0},
            "push_duration_s": 0.01,
            "tolerance_Ns": 0.1,
            "ref_share": 0.9,
        },
    )
    assert "| none | 1.00 (fails 1.10) | recovered | 50.0 | 2 | none (no hook) | 20 / 60 | 500 / 1000 | 0.30 |" in md
    assert "| lunge | 0.95 (fails 1.05) | recovered | 50.0 | 2 | 2 / 4 | 22 / 66 | 510 / 1020 | 0.30 |" in md


def test_compare_takes_the_median_over_push_phases_and_keeps_each_phase(monkeypatch):
    """``phases``: one bisection per (strategy, direction, phase), the table's number is their median."""
    from types import SimpleNamespace

    import walker.experiments.baselines as baselines
    import walker.experiments.bisect_push as bisect_push

    seen = []
    # largest survived impulse by (strategy, phase): the lunge is best at 40 % only
    table = {("none", 0.3): 1.0, ("none", 0.4): 1.1, ("none", 0.6): 1.3, ("lunge", 0.3): 0.6}
    table |= {("lunge", 0.4): 2.0, ("lunge", 0.6): 0.9}

    def fake_bisect(name, configs, **kw):
        seen.extend(configs)
        return [
            SimpleNamespace(
                largest_survived_Ns=table[c["balance.strategy"], c["push.progress"]],
                smallest_failed_Ns=table[c["balance.strategy"], c["push.progress"]] + 0.1,
            )
            for c in configs
        ]

    hook_us = iter([1.0, 9.0, 5.0, 2.0, 3.0, 40.0])  # per run of the reference push: none, lunge, none, ...
    no_op_us = iter([0.7, 0.4, 0.5])  # the timer's own cost, once per round
    order = []

    def fake_run(scenario, no_op_hook=False):
        out = SimpleNamespace(status="recovered", metrics={"distance_m": 0.3}, columns={})
        order.append("no-op" if no_op_hook else scenario.balance.strategy)
        if no_op_hook:  # calibrated on the walker alone
            assert scenario.balance.strategy == "none" and scenario.push.force > 0
            return out, baselines.TickTimer(balance_s=[1e-6 * next(no_op_us)])
        us = next(hook_us)
        return out, baselines.TickTimer(balance_s=[1e-6 * us], tick_s=[1e-6 * us], control_s=[1e-6 * us])

    monkeypatch.setattr(bisect_push, "bisect_many", fake_bisect)
    monkeypatch.setattr(baselines, "timed_run", fake_run)
    monkeypatch.setattr(baselines, "push_metrics", lambda *a, **kw: {"steps_to_stabilize": 1.0})
    base = {"duration": 8.0, "push.progress": 0.4, "push.phase": "left_single", "push.duration": 0.01}
    results, ref, settings = baselines.compare(
        "paper-push", base, {"lat": 270.0}, strategies=("none", "lunge"), phases=(0.3, 0.4, 0.6), timing_runs=3
    )
    assert sorted((c["balance.strategy"], c["push.progress"]) for c in seen) == sorted(table)
    by = {r.strategy: r for r in results}
    assert by["none"].largest_Ns["lat"] == 1.1 and by["lunge"].largest_Ns["lat"] == 0.9  # medians, not 40 %'s
    assert by["lunge"].by_phase["lat"] == (0.6, 2.0, 0.9) and by["none"].failed_Ns["lat"] == 1.1 + 0.1
    assert ref == 0.9 * 0.9 and settings["phases"] == (0.3, 0.4, 0.6)
    # three interleaved timing runs per strategy, each cost their median (none: 1, 5, 3 us; lunge: 9, 2, 40 us)
    assert by["none"].balance_us == pytest.approx((3.0, 3.0)) and by["lunge"].tick_us == pytest.approx((9.0, 9.0))
    # the timer's own cost: one no-op run after each round of the strategies, their median
    assert order == ["none", "lunge", "no-op"] * 3 and settings["timer_overhead_us"] == pytest.approx(0.5)
    md = baselines.markdown(results, ref, settings)
    assert "largest survived lat [N s] median (at 30 / 40 / 60 %)" in md
    assert "| lunge | 0.90 (0.60 / 2.00 / 0.90) |" in md
    assert "the median over pushes 30, 40, 60 % into the single support" in md
    assert "missed: lunge 0.90 N s, best 1.10 N s (none)" in md
    assert "Timer's own cost: 0.5 us per hook call" in md


def test_tick_timer_gives_a_controller_without_a_strategy_a_timed_no_op_hook():
    c = _Controller()
    c.lipm_walker.strategy = None
    timer = TickTimer(no_op_hook=True)
    stepper = timer(c)
    assert [stepper.step(i) for i in range(4)] == [0, 2, 4, 6] and len(timer.balance_s) == 4
    assert max(timer.balance_s) < 0.001  # a call that does nothing: the timer's own cost only
    own = _Controller()
    hook = own.lipm_walker.strategy
    TickTimer(no_op_hook=True)(own).step(1)
    assert hook.calls == 1  # a strategy is timed, never replaced
