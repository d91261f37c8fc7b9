"""The lunge as a balance strategy: the deviation it keeps, once per footstep, eq. 15 in the walker's own model."""

from __future__ import annotations

import numpy as np
import pytest

from walker.balance.api import BalanceStrategy, PlanChange
from walker.balance.limits import StepLimits
from walker.balance.lunge import LungeParams, LungeStrategy
from walker.control import WalkerConfig
from walker.control.lipm_walker import LipmWalker
from walker.experiments.lunge_check import lunge_check
from walker.experiments.scenario import Scenario
from walker.lipm import Correction
from walker.lipm.lunge import deviation_matrix
from walker.robots import load_robot

SETUP = load_robot("nao_like").setup
SOLES = SETUP.sole_positions()
PLAN = Scenario(duration=9.0).plan(tuple(SOLES["left"][:2]), tuple(SOLES["right"][:2]))
K = round(PLAN[4].t_begin / 0.01) - 20  # 0.2 s before footstep 4 lands: it is the lunge's footstep
WIDE = StepLimits(max_dx=0.5, max_dy=0.5, min_width=0.0, max_width=0.5, max_length=0.5)


def _walker(k: int = 0, **config) -> LipmWalker:
    walker = LipmWalker(PLAN, WalkerConfig(**config), SETUP.kinematics.mass, SETUP.com())
    walker.k = k
    return walker


def _correction(T: int, e_now: np.ndarray) -> Correction:
    return Correction(np.zeros((2, 2)), e_now, e_now, T)


def test_the_lunge_is_a_balance_strategy_and_moves_a_footstep_and_every_later_one():
    strategy = LungeStrategy(LungeParams(bias_time_constant=0.0))
    assert isinstance(strategy, BalanceStrategy)
    walker = _walker(K)
    e = np.array([[0.004, -0.003], [0.1, 0.0], [0.0, 0.0]])  # 2 cm of DCM forward
    change = strategy.decide(walker.view(_correction(K - 1, e)))
    assert isinstance(change, PlanChange) and change.plan is not PLAN
    moved = [i for i in range(len(PLAN)) if (change.plan[i].x, change.plan[i].y) != (PLAN[i].x, PLAN[i].y)]
    assert moved == list(range(4, len(PLAN)))  # the next footstep and every later one (eqs. 17-19)
    assert change.frame == K + 20 and change.plan[4].x > PLAN[4].x  # the paper's step, from the landing, forward


def test_below_the_threshold_nothing_moves_and_the_deviation_decays_with_the_closed_loop():
    strategy = LungeStrategy(LungeParams(threshold=0.02, bias_time_constant=0.0))
    walker = _walker(K)
    e = np.array([[0.002, 0.0], [0.03, 0.0], [0.0, 0.0]])  # 6.9 mm of DCM: below 2 cm
    assert strategy.decide(walker.view(_correction(K - 1, e))) is None
    D0 = strategy.deviation.copy()
    M = deviation_matrix(walker.gains)
    for j in range(1, 30):
        walker.k = K + j
        assert strategy.decide(walker.view(_correction(K - 1 + j, np.zeros((3, 2))))) is None
        np.testing.assert_allclose(strategy.deviation, np.linalg.matrix_power(M, j) @ D0, atol=1e-15)


def test_each_footstep_is_decided_once_and_what_the_limits_clip_waits_for_the_next():
    strategy = LungeStrategy(
        LungeParams(bias_time_constant=0.0, lookahead=100, threshold=0.01), StepLimits(max_dx=0.01)
    )
    walker = _walker(K)
    e = np.array([[0.01, 0.0], [0.2, 0.0], [0.0, 0.0]])  # far beyond the 1 cm a step may change
    change = strategy.decide(walker.view(_correction(K - 1, e)))
    assert change is not None and change.plan[4].x - PLAN[4].x == pytest.approx(0.01)
    rec = strategy.steps[4]
    assert rec["requested"][0] > 0.01 and rec["clipped"][0] == pytest.approx(rec["requested"][0] - 0.01)
    left = strategy.deviation.copy()
    assert np.all(np.abs(left[1:3, 0]) > 0) and not np.any(left[:, 1])  # the clipped part stays, x only
    walker.pattern.apply(change, K)
    walker.k = K + 1
    assert strategy.decide(walker.view(_correction(K, np.zeros((3, 2))))) is None  # footstep 4 is decided
    # once footstep 4 has landed, the next one takes what is left of the deviation, propagated to then
    k = K + 22
    walker.k = k
    M = deviation_matrix(walker.gains)
    expected = np.linalg.matrix_power(M, k - K) @ left  # from frame K - 1 to k - 1
    nxt = strategy.decide(walker.view(_correction(k - 1, np.zeros((3, 2)))))
    assert nxt is not None and strategy.decisions[-1]["footstep"] == 5
    np.testing.assert_allclose(strategy.decisions[-1]["deviation"], expected, atol=1e-15)


@pytest.mark.parametrize("foot_mass", [0.0, 1.2])
@pytest.mark.parametrize("delay", [0, 1, 3])
@pytest.mark.parametrize("shape", ["step", "ramp"])
def test_eq15_holds_in_the_walkers_own_model(foot_mass, delay, shape):
    """``walker lunge-check``'s replay: a unit error at T, lunged on the footstep landing at T + t, moves the
    reference u(T + 1) sees as the lunge's gain assumed, and the ZMP deviates by C e at T + 1 and by -C e at
    T + 2 (paper eq. 15), whatever the feet point masses, the measurement delay and the reference's shape."""
    scenario = Scenario(duration=5.0).with_params(
        {
            "walker.foot_mass": foot_mass,
            "walker.sensor_delay_frames": delay,
            "walker.servo_lead_frames": 3,
            "balance.lunge.shape": shape,
        }
    )
    report = lunge_check(scenario, frames=[7, 40])
    assert report["t"] == [7, 40] and not report["not_reached"]
    for a in "xy":
        np.testing.assert_allclose(report["effective_ratio"][a], 1.0, atol=1e-6)
        paper = np.array(report["paper_ratio"][a])
        if foot_mass == 0.0 and shape == "step":  # the walker's reference is then the paper's
            np.testing.assert_allclose(paper, 1.0, atol=1e-9)
        else:
            assert np.abs(paper - 1.0).max() > 0.05
    assert max(report["eq15_residual_m"]) <= 1e-9
    # what eq. 15 does not fix: afterwards the ZMP follows its modified reference closer than without the lunge
    for name in ("com", "com_velocity"):
        assert max(report["after_m"][name]) < 0.5 * min(report["after_without_lunge_m"][name])
