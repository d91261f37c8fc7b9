"""Servo-compliance feedforward: the compiled static torques g(q) - sum J^T w against Pinocchio's Python bindings,
their signs and balance, the split of the ground force between the feet, and the stiffness checks."""

import numpy as np
import pinocchio as pin
import pytest

from walker.control.compliance import foot_loads, inverse_stiffness, split_between_feet
from walker.control.servo_targets import ServoTargets
from walker.errors import ConfigError
from walker.kinematics import WholeBodyIK
from walker.robots import load_robot

G, ZC = 9.81, 0.26


@pytest.fixture(scope="module")
def setup():
    return load_robot("nao_like").setup


def _stage(setup):
    ik = WholeBodyIK(setup.kinematics, setup.ik_config(2), setup.q_stand)
    return ServoTargets(ik, 0.01, None, setup.servo_stiffness, setup.coupled_joints, 1.0, G, ZC)


def _reference(setup, q, support, zmp, com):
    """g(q) - sum_i J_i^T w_i by Pinocchio's Python bindings: computeGeneralizedGravity and the soles'
    LOCAL_WORLD_ALIGNED frame Jacobians, the LIPM force m (omega^2 (c - p), g) shared by foot_loads."""
    kin = setup.kinematics
    m, d = kin.model, kin.model.createData()
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    fids = {side: kin.frame_id(name) for side, name in (("left", "l_sole"), ("right", "r_sole"))}
    o = {side: d.oMf[fid].translation.copy() for side, fid in fids.items()}
    sl, sr, lx, ly, rx, ry = foot_loads(support, zmp, o["left"], o["right"])
    w2 = G / ZC
    force = kin.mass * np.array([w2 * (com[0] - zmp[0]), w2 * (com[1] - zmp[1]), G])
    tau = pin.computeGeneralizedGravity(m, d, q).copy()
    for side, share, cop in (("left", sl, (lx, ly)), ("right", sr, (rx, ry))):
        if share > 0.0:
            f = share * force
            r = np.array([cop[0], cop[1], o[side][2]])
            J = pin.getFrameJacobian(m, d, fids[side], pin.LOCAL_WORLD_ALIGNED)
            tau -= J.T @ np.concatenate([f, np.cross(r - o[side], f)])
    return tau, (sl, sr, lx, ly, rx, ry), force, o


def _rnea(setup, q, loads, force, o):
    """The same torques by the recursive Newton-Euler algorithm with the wrenches as external forces."""
    kin = setup.kinematics
    m, d = kin.model, kin.model.createData()
    pin.forwardKinematics(m, d, q)
    fext = pin.StdVec_Force()
    for _ in range(m.njoints):
        fext.append(pin.Force.Zero())
    sl, sr, lx, ly, rx, ry = loads
    for side, share, cop in (("left", sl, (lx, ly)), ("right", sr, (rx, ry))):
        if share > 0.0:
            joint = m.frames[kin.frame_id("l_sole" if side == "left" else "r_sole")].parentJoint
            f = share * force
            r = np.array([cop[0], cop[1], o[side][2]])
            fext[joint] = fext[joint] + d.oMi[joint].actInv(pin.Force(f, np.cross(r, f)))
    return pin.rnea(m, d, q, np.zeros(m.nv), np.zeros(m.nv), fext)


@pytest.mark.parametrize("support", [None, "left", "right"])
def test_the_compiled_torques_are_pinocchios_gravity_less_the_frame_jacobians_wrenches(setup, support):
    stage = _stage(setup)
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = setup.q_stand.copy()
        q[7:] += rng.normal(scale=0.05, size=len(q) - 7)
        zmp, com = rng.normal(scale=0.03, size=2), rng.normal(scale=0.03, size=2)
        tau = stage.torques(q, support, zmp, com)
        ref, loads, force, o = _reference(setup, q, support, zmp, com)
        scale = setup.kinematics.mass * G
        assert np.max(np.abs(tau - ref)) < 1e-12 * scale
        assert np.max(np.abs(tau - _rnea(setup, q, loads, force, o))) < 1e-12 * scale


@pytest.mark.parametrize("support", [None, "left", "right"])
def test_base_rows_vanish_when_the_ground_force_balances_gravity_at_the_com(setup, support):
    stage = _stage(setup)
    q = setup.q_stand.copy()
    q[7 + setup.kinematics.joint_index("LHipRoll")] += 0.05  # some asymmetry
    com = setup.com(q)
    # the ZMP under the CoM and no horizontal force: the ground wrench holds the robot exactly
    tau = stage.torques(q, support, com[:2], com[:2])
    assert np.max(np.abs(tau[:6])) < 1e-9 * setup.kinematics.mass * G + 1e-9
    # a ZMP 2 cm ahead of the CoM leaves the moment m g * 0.02 about the y axis on the base
    ahead = com[:2] + np.array([0.02, 0.0])
    tau2 = stage.torques(q, support, ahead, ahead)
    assert abs(abs(tau2[4]) - setup.kinematics.mass * G * 0.02) < 0.05 * setup.kinematics.mass * G * 0.02 + 1e-3


def test_single_support_loads_the_stance_leg_and_the_swing_leg_holds_only_its_weight(setup):
    stage = _stage(setup)
    q = setup.q_stand
    com = setup.com(q)
    tau = stage.torques(q, "left", np.array([com[0], 0.05]), com[:2])[6:]
    names = setup.kinematics.joint_names
    # the stance hip roll holds the upper body over the foot; the swing hip roll only its own leg
    l_roll, r_roll = abs(tau[names.index("LHipRoll")]), abs(tau[names.index("RHipRoll")])
    assert l_roll > 1.0 > r_roll


def test_the_split_keeps_the_force_at_the_zmp(setup):
    rng = np.random.default_rng(3)
    for _ in range(200):
        o_l, o_r, p = rng.normal(scale=0.1, size=2), rng.normal(scale=0.1, size=2), rng.normal(scale=0.15, size=2)
        alpha, off = split_between_feet(p, o_l, o_r)
        assert 0.0 <= alpha <= 1.0
        # the shares at their points (each foot's point plus the offset) put the total at p
        assert np.allclose(alpha * (o_l + off) + (1.0 - alpha) * (o_r + off), p, rtol=0, atol=1e-15)
        seg = o_l - o_r
        assert alpha == pytest.approx(np.clip((p - o_r) @ seg / (seg @ seg), 0.0, 1.0), abs=1e-15)
        sl, sr, lx, ly, rx, ry = foot_loads(None, p, o_l, o_r)
        assert (sl, sr) == (alpha, 1.0 - alpha) and np.array_equal([lx, ly, rx, ry], [*(o_l + off), *(o_r + off)])
    o = np.array([0.1, 0.2])
    assert split_between_feet(np.zeros(2), o, o)[0] == 0.5  # coincident feet share equally
    assert foot_loads("left", np.array([0.01, 0.02])) == (1.0, 0.0, 0.01, 0.02, 0.0, 0.0)
    assert foot_loads("right", [0.01, 0.02]) == (0.0, 1.0, 0.0, 0.0, 0.01, 0.02)
    with pytest.raises(ConfigError, match=r"support = 'middle' is not a valid choice; valid choices: 'left'"):
        foot_loads("middle", o)


def test_bad_stiffness_is_rejected_with_the_expected_shape(setup):
    kin = setup.kinematics
    with pytest.raises(ConfigError, match=r"servo stiffness has shape \(3,\); expected \(24,\)"):
        inverse_stiffness(kin, np.ones(3))
    with pytest.raises(ConfigError, match="finite and >= 0"):
        inverse_stiffness(kin, -np.ones(24))
    kp = np.ones(24)
    kp[kin.joint_index("LHipYawPitch")] = 0.0
    with pytest.raises(ConfigError, match=r"coupled joint driver 'LHipYawPitch' needs a servo stiffness > 0"):
        inverse_stiffness(kin, kp, setup.coupled_joints)
    inv, pairs = inverse_stiffness(kin, setup.servo_stiffness, setup.coupled_joints)
    ((a, b),) = pairs
    assert inv[b] == 0.0 and inv[a] == 1.0 / setup.servo_stiffness[a]  # the follower has no motor
