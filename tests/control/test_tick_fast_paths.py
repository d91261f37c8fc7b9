"""The walking controller's float fast paths equal their numpy forms bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from walker.control import WalkerConfig, WalkingController, nao_like_setup
from walker.experiments.scenario import Scenario


@pytest.fixture(scope="module")
def setup():
    return nao_like_setup()


@pytest.mark.parametrize("foot_mass", [1.2, 0.0])
def test_measurement_error_equals_the_observer_error_of_the_body_conversions(setup, foot_mass):
    soles = setup.sole_positions()
    plan = Scenario(duration=6.0).plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    ctrl = WalkingController(setup, plan, WalkerConfig(foot_mass=foot_mass))
    ctrl._ensure_terms(len(ctrl.ref))
    rng = np.random.default_rng(7)
    for _ in range(200):
        j = int(rng.integers(0, len(ctrl.ref)))
        com, zmp = rng.normal(scale=0.1, size=3), rng.normal(scale=0.1, size=2)
        ctrl.observer.x_obs = rng.normal(scale=0.1, size=(3, 2))
        plain = ctrl.observer.error(ctrl._body_com(com[:2], ctrl.samples[j, :, :2]), ctrl._body_zmp(zmp, j))
        assert np.array_equal(ctrl._measurement_error(com, zmp, j), plain)


def test_the_support_sole_lookup_equals_both_planned_soles(setup):
    soles = setup.sole_positions()
    plan = Scenario(duration=6.0).plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    ctrl = WalkingController(setup, plan, WalkerConfig())
    for t in np.arange(-0.1, plan.t_final + 0.1, 0.01).tolist():
        plain, lazy = ctrl._plan_soles(t), ctrl._plan_sole_lookup(t)
        assert list(lazy) == list(plain) and len(lazy) == 2
        for side in ("right", "left"):
            assert np.array_equal(lazy[side], plain[side])
    with pytest.raises(KeyError):
        ctrl._plan_sole_lookup(0.0)["middle"]


def test_sole_targets_reused_for_the_same_pose_equal_fresh_placements(setup):
    from walker.gait import FootPose
    from walker.kinematics import sole_placement

    soles = setup.sole_positions()
    plan = Scenario(duration=6.0).plan(tuple(soles["left"][:2]), tuple(soles["right"][:2]))
    ctrl = WalkingController(setup, plan, WalkerConfig())
    a, b = FootPose(0.1, 0.05, 0.0, 0.2), FootPose(0.12, 0.05, 0.01, 0.2)
    for pose in (a, a, FootPose(0.1, 0.05, 0.0, 0.2), b, b, a):
        M = ctrl._sole_target(0, pose)
        assert np.array_equal(M.homogeneous, sole_placement(pose.x, pose.y, pose.z, pose.yaw).homogeneous)
