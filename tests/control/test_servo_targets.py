"""The servo targets from the IK's solutions (walker.control.servo_targets): each term does what it says, the stage
runs on the IK's kinematics of its solution, copies continue as the original, and bad input is refused by name."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from walker.control.servo_targets import ServoTargets
from walker.errors import ConfigError
from walker.kinematics import IKTarget, WholeBodyIK, sole_placement
from walker.robots import load_robot

G, ZC, DT = 9.81, 0.26, 0.01


@pytest.fixture(scope="module")
def nao():
    return load_robot("nao_like").setup


def _ik(setup):
    return WholeBodyIK(setup.kinematics, setup.ik_config(3), setup.q_stand)


def _targets(setup, n, seed):
    """n targets along a wandering path (CoM, a lifted left sole, a turned right sole)."""
    soles = setup.sole_positions()
    com = setup.com(setup.q_stand)
    rng = np.random.default_rng(seed)
    for _ in range(n):
        dx, dy, dz, lift = rng.uniform(-1.0, 1.0, 4)
        yield IKTarget(
            com=com + np.array([0.02 * dx, 0.015 * dy, 0.005 * dz]),
            left_sole=sole_placement(soles["left"][0] + 0.01 * dx, soles["left"][1], max(0.0, 0.01 * lift)),
            right_sole=sole_placement(soles["right"][0], soles["right"][1], 0.0, 0.05 * dz),
        )


def _offsets(setup, tau):
    """tau / kp of the joint torques, a coupled pair's summed on the driver (the module docstring, in numpy)."""
    kin = setup.kinematics
    t = np.array(tau, dtype=float)
    kp = np.array(setup.servo_stiffness, dtype=float)
    ((a, b),) = [(kin.joint_index(x), kin.joint_index(y)) for x, y in setup.coupled_joints]
    t[a] += t[b]
    t[b] = 0.0
    kp[b] = 0.0
    out = np.divide(t, kp, out=np.zeros_like(t), where=kp > 0.0)
    out[b] = out[a]
    return out


@pytest.mark.parametrize("share", [1.0, 0.4])
def test_the_terms_are_the_velocity_and_the_compliance_feedforward(nao, share):
    ik = _ik(nao)
    gain = 0.7 * nao.servo_lags()
    both = ServoTargets(ik, DT, gain, nao.servo_stiffness, nao.coupled_joints, share, G, ZC)
    lag_only = ServoTargets(ik, DT, gain, None, (), share, G, ZC)
    none = ServoTargets(ik, DT, None, None, (), share, G, ZC)
    previous = None
    for i, (target, support) in enumerate(zip(_targets(nao, 6, seed=5), (None, "left", "right") * 2, strict=True)):
        r = ik.solve(target)
        zmp = np.array([0.01 * i, -0.01 * i])
        com = zmp + np.array([-0.004, 0.003])
        tau = both.torques(r.q, support, zmp, com)
        q_t = both.targets(r, support, zmp, com)
        velocity = np.zeros(nao.kinematics.n_joints) if previous is None else gain * (r.joint_targets - previous) / DT
        # the first tick has no velocity term; the compliance term is share tau / kp, a coupled pair's at its driver
        assert np.allclose(q_t - r.joint_targets, velocity + share * _offsets(nao, tau[6:]), rtol=0, atol=1e-12)
        assert np.allclose(lag_only.targets(r, support, zmp, com) - r.joint_targets, velocity, rtol=0, atol=1e-12)
        a, b = (nao.kinematics.joint_index(n) for n in nao.coupled_joints[0])
        assert q_t[a] == q_t[b]  # the coupled pair gets one target
        assert none.targets(r, support, zmp, com) is r.joint_targets  # without either term: the IK's own
        if previous is not None:
            assert np.any(velocity != 0.0)
        previous = r.joint_targets


def test_the_stage_runs_on_the_iks_kinematics_of_its_solution(nao):
    # right after the solve the stage reads the IK's kinematics of the solution; with them moved elsewhere, or
    # without the solution's Jacobians, it evaluates the solution itself: the same torques bit for bit
    ik, other = _ik(nao), _ik(nao)
    stage = ServoTargets(ik, DT, None, nao.servo_stiffness, nao.coupled_joints, 1.0, G, ZC)
    plain = ServoTargets(other, DT, None, nao.servo_stiffness, nao.coupled_joints, 1.0, G, ZC)
    assert ik.jacobians_at_result  # the stage asked for the solution's Jacobians
    other.jacobians_at_result = False
    zmp, com = np.array([0.01, 0.0]), np.array([0.0, 0.0])
    for target in _targets(nao, 4, seed=9):
        r = ik.solve(target, max_iterations=1)  # ends on the iteration limit: the result evaluated last
        fresh = stage.torques(r.q, None, zmp, com)
        ik.kernel.sole_origins(nao.q_stand)  # the IK's kinematics moved to another configuration
        again = stage.torques(r.q.copy(), None, zmp, com)
        assert fresh.tobytes() == again.tobytes()
        r2 = other.solve(target, max_iterations=1)
        assert np.array_equal(r2.q, r.q)
        assert plain.torques(r2.q, None, zmp, com).tobytes() == fresh.tobytes()


def test_a_copy_of_the_stage_continues_as_the_original(nao):
    ik = _ik(nao)
    stage = ServoTargets(ik, DT, nao.servo_lags(), nao.servo_stiffness, nao.coupled_joints, 1.0, G, ZC)
    targets = list(_targets(nao, 5, seed=6))
    zmp = com = np.array([0.005, 0.0])
    for target in targets[:2]:
        stage.targets(ik.solve(target), "left", zmp, com)
    for twin in (copy.deepcopy(stage), pickle.loads(pickle.dumps(stage))):
        assert twin.ik is not ik and twin.ik.jacobians_at_result
        original = copy.deepcopy(stage)
        for target in targets[2:]:
            a = original.targets(original.ik.solve(target), None, zmp, com)
            b = twin.targets(twin.ik.solve(target), None, zmp, com)
            assert a.tobytes() == b.tobytes()


def test_bad_input_to_the_stage_is_refused_by_name(nao):
    ik = _ik(nao)
    args = (nao.coupled_joints, 1.0, G, ZC)
    with pytest.raises(ConfigError, match=r"ServoTargets.lag_gain must be finite with shape \(24,\)"):
        ServoTargets(ik, DT, np.zeros(3), nao.servo_stiffness, *args)
    with pytest.raises(ConfigError, match=r"servo stiffness has shape \(5,\); expected \(24,\)"):
        ServoTargets(ik, DT, None, np.ones(5), *args)
    with pytest.raises(ConfigError, match=r"ServoTargets.dt = 0.0 s is out of range; valid range is \(0, inf\) s"):
        ServoTargets(ik, 0.0, None, nao.servo_stiffness, *args)
    with pytest.raises(ConfigError, match=r"unknown joint 'Knee'; valid joints: "):
        ServoTargets(ik, DT, None, nao.servo_stiffness, (("Knee", "LKneePitch"),), 1.0, G, ZC)
    stage = ServoTargets(ik, DT, None, nao.servo_stiffness, *args)
    r = ik.solve(next(_targets(nao, 1, seed=7)))
    with pytest.raises(ConfigError, match=r"support = 'both' is not a valid choice"):
        stage.targets(r, "both", np.zeros(2), np.zeros(2))
    with pytest.raises(ConfigError, match=r"zmp must have at least 2 entries"):
        stage.targets(r, "left", np.zeros(1), np.zeros(2))
    with pytest.raises(ConfigError, match=r"configuration has shape \(3,\)"):
        stage.torques(np.zeros(3), "left", np.zeros(2), np.zeros(2))
    with pytest.raises(ConfigError, match=r"ServoTargets.torques needs a servo stiffness"):
        ServoTargets(ik, DT, None, None, *args).torques(r.q, "left", np.zeros(2), np.zeros(2))
