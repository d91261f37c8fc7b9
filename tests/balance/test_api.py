"""The one balance API: the registry builds every strategy from its own table, the view is read-only, a plan change
is checked, and the flat keys of earlier versions are refused with the names that replaced them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from walker.balance import STRATEGIES, BalanceConfig, StrategyContext, build_strategy
from walker.balance.api import BalanceStrategy, PatternLaw, PlanChange
from walker.control import WalkerConfig
from walker.control.lipm_walker import LipmWalker
from walker.errors import ConfigError
from walker.experiments.scenario import Scenario, scenario_from_table
from walker.lipm import Correction, LipmParams
from walker.robots import load_robot

SETUP = load_robot("nao_like").setup
SOLES = SETUP.sole_positions()
PLAN = Scenario(duration=6.0).plan(tuple(SOLES["left"][:2]), tuple(SOLES["right"][:2]))
CONTEXT = StrategyContext(lipm=LipmParams(), speed=(0.05, 0.0), sole=SETUP.sole())


def test_the_registry_builds_each_strategy_from_its_table():
    assert tuple(STRATEGIES) == ("none", "lunge", "capture_point", "mpc")
    built = {name: build_strategy(BalanceConfig(strategy=name), CONTEXT) for name in STRATEGIES}
    assert built["none"] is None
    assert isinstance(built["lunge"], BalanceStrategy) and isinstance(built["capture_point"], BalanceStrategy)
    assert isinstance(built["mpc"], PatternLaw) and not isinstance(built["mpc"], BalanceStrategy)
    assert STRATEGIES["mpc"].whole_body_lipm and not STRATEGIES["lunge"].whole_body_lipm
    config = BalanceConfig(strategy="lunge", lunge=dataclasses.replace(BalanceConfig().lunge, threshold=0.006))
    assert build_strategy(config, CONTEXT).params.threshold == 0.006  # type: ignore[union-attr]


def test_the_view_is_read_only_and_holds_no_way_back_to_the_walker():
    walker = LipmWalker(PLAN, WalkerConfig(), SETUP.kinematics.mass, SETUP.com())
    delta = np.array([[0.01, 0.0], [0.0, 0.0]])
    view = walker.view(Correction(delta, np.zeros((3, 2)), np.zeros((3, 2)), -1))
    for name in ("reference", "window", "x_hat"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(view, name)[0, 0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        view.k = 3  # type: ignore[misc]
    values = [getattr(view, f.name) for f in dataclasses.fields(view)]
    assert not any(v is walker or v is walker.pattern or v is walker.observer for v in values)
    assert view.T == -1 and view.time == walker.pattern.t0 and view.frame_of(view.time + 0.5) == 50


def test_a_plan_change_checks_its_arguments():
    with pytest.raises(ConfigError, match="PlanChange.plan must be a FootstepPlan, got list"):
        PlanChange(list(PLAN), frame=3)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"PlanChange.shift must have shape \(2,\) or \(n, 2\), got \(3,\)"):
        PlanChange(PLAN, frame=3, shift=np.zeros(3))


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("threshold", "balance.lunge.threshold"),
        ("lookahead", "balance.lunge.lookahead"),
        ("max_dy", "balance.limits.max_dy"),
        ("dcm_threshold", "balance.capture_point.threshold"),
        ("mpc_w_zmp", "balance.mpc.w_zmp"),
        ("freeze_before_touchdown", "balance.limits.freeze_before_touchdown"),
    ],
)
def test_the_flat_keys_of_earlier_versions_name_their_new_keys(old, new):
    with pytest.raises(ConfigError, match=rf"balance\.{old} has been renamed: use {new}"):
        Scenario().with_params({f"balance.{old}": 0.01})
    with pytest.raises(ConfigError, match=rf"balance\.{old} has been renamed: use {new}"):
        scenario_from_table({"balance": {"strategy": "lunge", old: 0.01}})


def test_per_strategy_tables_are_validated_by_their_own_dataclass():
    table = {"balance": {"strategy": "capture_point", "capture_point": {"threshold": 0.03, "release": 0.02}}}
    assert scenario_from_table(table).balance.capture_point.threshold == 0.03
    with pytest.raises(
        ConfigError, match=r"balance.capture_point.release = 0.04 m is out of range; valid range is \[0, 0.03\] m"
    ):
        scenario_from_table({"balance": {"capture_point": {"threshold": 0.03, "release": 0.04}}})
    with pytest.raises(ConfigError, match=r"unknown key\(s\) in \[balance.mpc\]: thresh; valid keys:"):
        scenario_from_table({"balance": {"mpc": {"thresh": 1.0}}})
    with pytest.raises(ConfigError, match="balance.strategy = 'lunges' is not a valid choice"):
        Scenario().with_params({"balance.strategy": "lunges"})
