"""The walker's kinematics on the Nao-like model: finite-difference checks of the Jacobians the IK uses, and IK
convergence from the stand to reachable targets (the example-robot-data humanoids: tests/kinematics)."""

import numpy as np
import pinocchio as pin
import pytest

from walker.kinematics import IKTarget, WholeBodyIK
from walker.robots import load_robot


@pytest.fixture(scope="module")
def setup():
    return load_robot("nao_like").setup


def _legs_moved(setup, rng, scale=0.08):
    rb = setup.kinematics
    v = np.zeros(rb.model.nv)
    v[:6] = rng.normal(scale=0.02, size=6)
    for i, j in enumerate(rb.joint_names):
        if j not in setup.held_joints:
            v[6 + i] = rng.normal(scale=scale)
    a, b = (rb.joint_index(n) for n in setup.coupled_joints[0])
    v[6 + b] = v[6 + a]  # the HipYawPitch pair moves together
    q = pin.integrate(rb.model, setup.q_stand, v)
    return np.clip(q, rb.model.lowerPositionLimit, rb.model.upperPositionLimit)


def test_com_and_sole_jacobians_match_central_differences(setup):
    rb = setup.kinematics
    q = _legs_moved(setup, np.random.default_rng(3))
    rb.update(q)
    J = np.vstack([rb.com_jacobian(), rb.frame_jacobian("l_sole"), rb.frame_jacobian("r_sole")])
    M0 = [rb.placement("l_sole"), rb.placement("r_sole")]

    def f(qq):
        rb.update(qq, jacobians=False)
        out = [rb.com()]
        for frame, M in zip(("l_sole", "r_sole"), M0, strict=True):
            P = rb.placement(frame)
            # LOCAL_WORLD_ALIGNED: translation rate and world angular velocity
            out += [P.translation, pin.log3(P.rotation @ M.rotation.T)]
        return np.concatenate(out)

    h = 1e-6
    fd = np.zeros_like(J)
    for k in range(rb.model.nv):
        dv = np.zeros(rb.model.nv)
        dv[k] = h
        fd[:, k] = (f(pin.integrate(rb.model, q, dv)) - f(pin.integrate(rb.model, q, -dv))) / (2 * h)
    assert np.max(np.abs(J - fd)) < 1e-6
    assert np.max(np.abs(J)) > 0.1  # not trivially zero


def test_ik_reaches_reachable_targets_from_the_stand_within_a_few_ticks(setup):
    rb = setup.kinematics
    for seed in range(3):
        q_star = _legs_moved(setup, np.random.default_rng(10 + seed), scale=0.05)
        rb.update(q_star, jacobians=False)
        target = IKTarget(com=rb.com(), left_sole=rb.placement("l_sole"), right_sole=rb.placement("r_sole"))
        ik = WholeBodyIK(rb, setup.ik_config(20), setup.q_stand.copy())
        res = ik.solve(target)
        assert res.report.converged, res.report
        assert res.report.com_error < 1e-5 and res.report.left_position_error < 1e-5
        assert res.report.right_position_error < 1e-5
        a, b = (rb.joint_index(n) for n in setup.coupled_joints[0])
        assert res.joint_targets[a] == res.joint_targets[b]  # the coupling is exact
        assert res.q[7 + a] == res.q[7 + b]
        assert res.report.iterations <= 10
        # what Pinocchio's Python bindings compute at the solution (the compiled solver's kinematics are its own)
        m, d = rb.model, rb.model.createData()
        pin.forwardKinematics(m, d, res.q)
        pin.updateFramePlacements(m, d)
        com = pin.centerOfMass(m, d, res.q)
        assert np.linalg.norm(com - target.com) < 1e-6
        for frame, M in (("l_sole", target.left_sole), ("r_sole", target.right_sole)):
            P = d.oMf[rb.frame_id(frame)]
            assert np.linalg.norm(P.translation - M.translation) < 1e-6
            assert np.linalg.norm(pin.log3(P.rotation @ M.rotation.T)) < 1e-6
        assert np.linalg.norm(com - target.com) == pytest.approx(res.report.com_error, abs=1e-15)
