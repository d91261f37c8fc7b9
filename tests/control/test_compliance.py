"""Servo-compliance feedforward: sign and balance checks of g(q) - J^T w, coupling, offsets tau / kp."""

import numpy as np
import pytest

from walker.control import nao_like_setup
from walker.control.compliance import ComplianceFeedforward
from walker.errors import ConfigError

G, ZC = 9.81, 0.26


@pytest.fixture(scope="module")
def setup():
    return nao_like_setup()


def _ff(setup):
    return ComplianceFeedforward(setup.kinematics, setup.servo_stiffness, "l_sole", "r_sole", setup.coupled_joints)


@pytest.mark.parametrize("support", [None, "left", "right"])
def test_base_rows_vanish_when_the_ground_force_balances_gravity_at_the_com(setup, support):
    ff = _ff(setup)
    q = setup.q_stand.copy()
    q[7 + setup.kinematics.joint_index("LHipRoll")] += 0.05  # some asymmetry
    com = setup.com(q)
    # the ZMP under the CoM and no horizontal force: the ground wrench holds the robot exactly
    tau = ff.generalized(q, support, com[:2], com[:2], G, ZC)
    assert np.max(np.abs(tau[:6])) < 1e-9 * setup.kinematics.mass * G + 1e-9
    # a ZMP 2 cm ahead of the CoM leaves the moment m g * 0.02 about the y axis on the base
    ahead = com[:2] + np.array([0.02, 0.0])
    tau2 = ff.generalized(q, support, ahead, ahead, G, ZC)
    assert abs(abs(tau2[4]) - setup.kinematics.mass * G * 0.02) < 0.05 * setup.kinematics.mass * G * 0.02 + 1e-3


def test_single_support_loads_the_stance_leg_and_the_swing_leg_holds_only_its_weight(setup):
    ff = _ff(setup)
    q = setup.q_stand
    com = setup.com(q)
    tau = ff.torques(q, "left", np.array([com[0], 0.05]), com[:2], G, ZC)
    names = setup.kinematics.joint_names
    # the stance hip roll holds the upper body over the foot; the swing hip roll only its own leg
    l_roll, r_roll = abs(tau[names.index("LHipRoll")]), abs(tau[names.index("RHipRoll")])
    assert l_roll > 1.0 > r_roll
    off = ff.offsets(tau)
    kp = setup.servo_stiffness
    i = names.index("LKneePitch")
    assert off[i] == pytest.approx(tau[i] / kp[i])
    a, b = names.index("LHipYawPitch"), names.index("RHipYawPitch")
    assert off[a] == off[b] == pytest.approx((tau[a] + tau[b]) / kp[a])


def test_bad_stiffness_is_rejected_with_the_expected_shape(setup):
    with pytest.raises(ConfigError, match=r"servo stiffness has shape \(3,\); expected \(24,\)"):
        ComplianceFeedforward(setup.kinematics, np.ones(3), "l_sole", "r_sole")
    with pytest.raises(ConfigError, match="finite and >= 0"):
        ComplianceFeedforward(setup.kinematics, -np.ones(24), "l_sole", "r_sole")
