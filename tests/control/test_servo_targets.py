"""The servo targets from the IK's joint targets (walker.control.servo_targets): the compiled stage gives the numpy
stage's numbers bit for bit, its terms do what they say, and bad input is refused by name."""

from __future__ import annotations

import copy
import itertools
import pickle

import numpy as np
import pytest

from walker.control import nao_like_setup
from walker.control.compliance import ComplianceFeedforward
from walker.control.servo_targets import ServoTargets
from walker.kinematics import IKTarget, WholeBodyIK, native, sole_placement

G, ZC, DT = 9.81, 0.26, 0.01


@pytest.fixture(scope="module")
def nao():
    return nao_like_setup()


def _compliance(setup):
    f, kin = setup.frames, setup.kinematics
    return ComplianceFeedforward(kin, setup.servo_stiffness, f.left_sole, f.right_sole, setup.coupled_joints)


def _stages(setup, lag=True, share=1.0):
    """The numpy stage and the compiled one, with the same settings."""
    gain = 0.7 * setup.servo_lags() if lag else None
    c = _compliance(setup)
    return ServoTargets(DT, gain, c, share, G, ZC), ServoTargets(DT, gain, c, share, G, ZC, native=True)


def _solutions(setup, n, seed):
    """n native IK solutions along a wandering target: (IKResult, the IK) after each solve."""
    ik = WholeBodyIK(setup.kinematics, setup.ik_config(3, "native"), setup.q_stand)
    soles = setup.sole_positions()
    com = setup.com(setup.q_stand)
    rng = np.random.default_rng(seed)
    for _ in range(n):
        dx, dy, dz, lift = rng.uniform(-1.0, 1.0, 4)
        target = IKTarget(
            com=com + np.array([0.02 * dx, 0.015 * dy, 0.005 * dz]),
            left_sole=sole_placement(soles["left"][0] + 0.01 * dx, soles["left"][1], max(0.0, 0.01 * lift)),
            right_sole=sole_placement(soles["right"][0], soles["right"][1], 0.0, 0.05 * dz),
        )
        yield ik.solve(target), ik


@pytest.mark.parametrize("lag, share", [(True, 1.0), (False, 1.0), (True, 0.4)])
def test_the_compiled_stage_gives_the_numpy_stage_targets_bit_for_bit(nao, lag, share):
    py, nat = _stages(nao, lag, share)
    zmps = (np.array([0.01, 0.0]), np.array([0.0, 0.08]), np.array([0.02, -0.09]))  # between, beyond either foot
    for i, ((result, ik), (support, zmp)) in enumerate(
        zip(_solutions(nao, 9, seed=4), itertools.product((None, "left", "right"), zmps), strict=True)
    ):
        com = zmp + np.array([-0.004 * i, 0.003])
        a = py.targets(result.q, result.joint_targets, support, zmp, com, ik.kernel)
        b = nat.targets(result.q, result.joint_targets, support, zmp, com, ik.kernel)
        assert a.tobytes() == b.tobytes(), (i, support)


def test_the_terms_are_the_velocity_and_the_compliance_feedforward(nao):
    c = _compliance(nao)
    gain = nao.servo_lags()
    both = ServoTargets(DT, gain, c, 1.0, G, ZC, native=True)
    none = ServoTargets(DT, None, None, 1.0, G, ZC, native=True)
    zmp = com = np.array([0.0, 0.0])
    solutions = _solutions(nao, 2, seed=5)
    r0, ik = next(solutions)
    first = both.targets(r0.q, r0.joint_targets, None, zmp, com, ik.kernel)
    tau = c.torques(r0.q, None, zmp, com, G, ZC, placed=None)
    # the first tick has no velocity term; the compliance term is tau / kp, a coupled pair's at its driver
    assert np.allclose(first - r0.joint_targets, c.offsets(tau), atol=1e-9)
    r1, _ = next(solutions)
    second = both.targets(r1.q, r1.joint_targets, None, zmp, com, ik.kernel)
    tau1 = c.torques(r1.q, None, zmp, com, G, ZC, placed=None)
    velocity = gain * (r1.joint_targets - r0.joint_targets) / DT
    assert np.allclose(second - r1.joint_targets, velocity + c.offsets(tau1), atol=1e-9)
    assert np.any(velocity != 0.0)
    # without either term the targets are the IK's own
    assert none.targets(r1.q, r1.joint_targets, None, zmp, com, ik.kernel) is r1.joint_targets


def test_a_copy_of_the_compiled_stage_continues_as_the_original(nao):
    _, nat = _stages(nao)
    solutions = _solutions(nao, 4, seed=6)
    zmp = com = np.array([0.005, 0.0])
    for r, ik in itertools.islice(solutions, 2):
        nat.targets(r.q, r.joint_targets, "left", zmp, com, ik.kernel)
    twin = copy.deepcopy(nat)
    again = pickle.loads(pickle.dumps(nat._kernel))
    for r, ik in solutions:
        previous = r.joint_targets - 0.01
        assert (
            again.targets(ik.kernel, r.joint_targets, previous, 1, zmp, com).tobytes()
            == nat._kernel.targets(ik.kernel, r.joint_targets, previous, 1, zmp, com).tobytes()
        )
        a = nat.targets(r.q, r.joint_targets, "left", zmp, com, ik.kernel)
        assert a.tobytes() == twin.targets(r.q, r.joint_targets, "left", zmp, com, ik.kernel).tobytes()


def test_bad_input_to_the_compiled_stage_is_refused_by_name(nao):
    _, nat = _stages(nao)
    r, ik = next(_solutions(nao, 1, seed=7))
    kernel, zmp = nat._kernel, np.zeros(2)
    with pytest.raises(ValueError, match=r"q_ik must have shape \(24,\), got \(3,\)"):
        kernel.targets(ik.kernel, np.zeros(3), None, 0, zmp, zmp)
    with pytest.raises(ValueError, match=r"previous must have shape \(24,\)"):
        kernel.targets(ik.kernel, r.joint_targets, np.zeros(5), 0, zmp, zmp)
    with pytest.raises(ValueError, match=r"support must be 0 \(double\), 1 \(left\) or 2 \(right\)"):
        kernel.targets(ik.kernel, r.joint_targets, None, 3, zmp, zmp)
    with pytest.raises(ValueError, match=r"zmp must have shape \(2,\)"):
        kernel.targets(ik.kernel, r.joint_targets, None, 0, np.zeros(1), zmp)
    make = native.load().ServoTargets
    args = dict(dt=DT, inv_kp=[1.0] * 4, pairs=[], share=1.0, gravity_vector=[0.0, 0.0, -G], fid_l=0, fid_r=1,
                gravity=G, com_height=ZC, mass=5.0)  # fmt: skip
    with pytest.raises(ValueError, match=r"lag_gain must have one entry per joint \(4\), got 2"):
        make(lag_gain=[0.1, 0.1], **args)
    with pytest.raises(ValueError, match=r"coupled joint indices must lie in \[0, 4\)"):
        make(lag_gain=[], **{**args, "pairs": [(0, 4)]})
    with pytest.raises(ValueError, match="dt must be > 0 s"):
        make(lag_gain=[], **{**args, "dt": 0.0})
    small = make(lag_gain=[], **args)  # 4 joints: not the Nao's 24
    with pytest.raises(ValueError, match="does not have the servo targets' joints"):
        small.targets(ik.kernel, np.zeros(4), None, 0, zmp, zmp)
