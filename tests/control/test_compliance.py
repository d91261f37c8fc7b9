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


def test_float_wrenches_equal_the_numpy_form_bit_for_bit(setup):
    rng = np.random.default_rng(3)
    cases = [(rng.normal(scale=0.1, size=3), rng.normal(scale=0.1, size=3)) for _ in range(200)]
    o = rng.normal(scale=0.1, size=3)
    cases.append((o, o + np.array([0.0, 0.0, 1e-3])))  # soles on top of each other: alpha = 1/2
    for o_l, o_r in cases:
        zmp = rng.normal(scale=0.15, size=2)  # often beyond a sole: alpha clipped to 0 or 1
        force = np.array([rng.normal(), rng.normal(), 30.0])
        for support in (None, "left", "right"):
            plain = ComplianceFeedforward.wrenches(None, {"left": o_l, "right": o_r}, support, zmp, force)
            fast = ComplianceFeedforward._wrenches_fast(o_l, o_r, support, *zmp.tolist(), force.tolist())
            assert [s for s, _ in fast] == list(plain)
            for side, (f, r) in fast:
                assert f == plain[side][0].tolist() and r == plain[side][1].tolist()


@pytest.mark.parametrize("support", [None, "left", "right"])
def test_generalized_forces_equal_rnea_with_the_plain_wrenches(setup, support):
    import pinocchio as pin

    ff = _ff(setup)
    m, d = ff.model, ff.model.createData()
    rng = np.random.default_rng(4)
    for i in range(5):
        if i == 3:
            ff.data = m.createData()  # its live views follow a new data
        q = setup.q_stand.copy()
        q[7:] += rng.normal(scale=0.05, size=len(q) - 7)
        zmp, com = rng.normal(scale=0.03, size=2), rng.normal(scale=0.03, size=2)
        pin.forwardKinematics(m, d, q)
        origins = {side: pin.updateFramePlacement(m, d, fid).translation for side, fid in ff.sole.items()}
        w2 = G / ZC
        force = ff.mass * np.array([w2 * (com[0] - zmp[0]), w2 * (com[1] - zmp[1]), G])
        force[2] = ff.mass * G
        fext = pin.StdVec_Force()
        for _j in range(m.njoints):
            fext.append(pin.Force.Zero())
        for side, (f, r) in ff.wrenches(origins, support, zmp, force).items():
            joint = ff._sole_frames[side][0]
            fext[joint] = d.oMi[joint].actInv(pin.Force(f, np.cross(r, f)))
        plain = pin.rnea(m, d, q, np.zeros(m.nv), np.zeros(m.nv), fext)
        assert np.array_equal(ff.generalized(q, support, zmp, com, G, ZC), plain)


def test_feedforward_from_the_ik_data_equals_its_own_forward_pass(setup):
    # The walking controller hands the IK's Pinocchio data to the feedforward (WholeBodyIK.solve leaves it at its
    # result): the torques must be those of the feedforward's own forward pass, bit for bit, whether the last
    # evaluation computed Jacobians (converged early) or only the kinematics (the iteration limit), and with
    # the joint placements the IK's data holds after a robot.update of its own at another configuration.
    from walker.kinematics import IKTarget, WholeBodyIK, sole_placement

    kin = setup.kinematics
    ik = WholeBodyIK(kin, setup.ik_config(2), setup.q_stand.copy())
    soles = setup.sole_positions()
    com0 = setup.com(setup.q_stand)
    ff, plain = _ff(setup), _ff(setup)
    rng = np.random.default_rng(0)
    iterations = set()
    for i in range(40):
        d = rng.normal(scale=0.004 if i % 2 else 1e-5, size=3)  # small ones converge in one step
        target = IKTarget(
            com=com0 + np.array([d[0], d[1], 0.0]),
            left_sole=sole_placement(soles["left"][0] + d[2], soles["left"][1], 0.01 * (i % 3 == 0)),
            right_sole=sole_placement(*soles["right"][:2]),
        )
        kin.update(setup.q_stand)  # someone else's update of the shared data before the solve (the estimator)
        limit = (0, 1, 2, 5)[i % 4]
        result = ik.solve(target, max_iterations=limit)
        iterations.add((result.iterations < limit, result.converged))
        support = (None, "left", "right")[i % 3]
        zmp, com = com0[:2] + d[:2], com0[:2]
        fast = ff.generalized(result.q, support, zmp, com, G, ZC, placed=kin.data)
        assert np.array_equal(fast, plain.generalized(result.q, support, zmp, com, G, ZC))
    # both endings: the limit reached (kinematics evaluated last), converged before it (Jacobians evaluated last)
    assert {(False, False), (True, True)} <= iterations
