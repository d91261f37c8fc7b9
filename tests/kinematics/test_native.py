"""The native kernels (walker._native): kinematics equal to Pinocchio's, the IK loop equal to the Python one."""

from __future__ import annotations

import copy
import dataclasses
import itertools
import sys

import numpy as np
import pinocchio as pin
import pytest

from walker.control import WalkerConfig, nao_like_setup
from walker.control.compliance import ComplianceFeedforward
from walker.errors import ConfigError, ModelError
from walker.kinematics import IKConfig, IKTarget, WholeBodyIK, example_robot, native, posture_of, sole_placement


@pytest.fixture(scope="module")
def nao():
    return nao_like_setup()


@pytest.fixture(scope="module")
def talos():
    return example_robot("talos")


def _random_configurations(model, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.clip(model.lowerPositionLimit, -3, 3), np.clip(model.upperPositionLimit, -3, 3)
    out = []
    for _ in range(n):
        q = lo + rng.random(model.nq) * (hi - lo)
        q[3:7] = rng.normal(size=4)
        q[3:7] /= np.linalg.norm(q[3:7])
        out.append(q)
    return out


@pytest.mark.parametrize("robot", ["nao", "talos"])
def test_kinematics_equal_pinocchio_at_random_configurations(robot, request):
    setup = request.getfixturevalue(robot)
    m = setup.kinematics.model
    d = m.createData()
    kin = native.load().Kinematics(native.native_model(m))
    rng = np.random.default_rng(3)
    worst = dict.fromkeys(("com", "Jcom", "frames", "J", "tau"), 0.0)
    for q in _random_configurations(m, 8, seed=1):
        pin.computeJointJacobians(m, d, q)
        pin.jacobianCenterOfMass(m, d, False)
        pin.updateFramePlacements(m, d)
        kin.forward(q)
        worst["com"] = max(worst["com"], np.abs(kin.com() - d.com[0]).max())
        worst["Jcom"] = max(worst["Jcom"], np.abs(kin.com_jacobian() - d.Jcom).max())
        for fid in range(m.nframes):
            R, p = kin.frame_placement(fid)
            M = d.oMf[fid]
            worst["frames"] = max(worst["frames"], np.abs(R - M.rotation).max(), np.abs(p - M.translation).max())
            J = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
            worst["J"] = max(worst["J"], np.abs(kin.frame_jacobian(fid) - J).max())
        # static forces: gravity and two point forces, against rnea at rest with the same external wrenches
        fext = [pin.Force.Zero() for _ in range(m.njoints)]
        joints = [m.njoints - 1, m.njoints // 2]
        forces, points = rng.normal(scale=50.0, size=(2, 3)), rng.normal(size=(2, 3))
        for j, f, r in zip(joints, forces, points, strict=True):
            fext[j] = fext[j] + d.oMi[j].actInv(pin.Force(f, np.cross(r, f)))
        zero = np.zeros(m.nv)
        tau = pin.rnea(m, d, q, zero, zero, fext)
        tau_native = kin.static_forces(m.gravity.linear, np.array(joints, dtype=np.int32), forces, points)
        worst["tau"] = max(worst["tau"], np.abs(tau_native - tau).max() / np.abs(tau).max())
    assert max(worst.values()) < 1e-12, worst


def test_integrate_and_difference_equal_pinocchio(talos):
    m = talos.kinematics.model
    ik = WholeBodyIK(talos.kinematics, _config(talos, backend="native"), talos.q_stand)
    rng = np.random.default_rng(5)
    for q in _random_configurations(m, 10, seed=2):
        for scale in (1e-7, 1e-3, 0.5):
            v = rng.normal(scale=scale, size=m.nv)
            assert np.abs(ik.kernel.integrate(q, v) - pin.integrate(m, q, v)).max() < 1e-14
            q1 = pin.integrate(m, q, v)
            assert np.abs(ik.kernel.difference(q, q1) - pin.difference(m, q, q1)).max() < 1e-12 * max(1.0, scale)


def test_box_qp_equals_the_python_ik_bounded_step_and_is_optimal():
    rng = np.random.default_rng(11)
    qp = native.load().box_qp
    for n in (3, 12, 18):
        for _ in range(20):
            A = rng.normal(size=(n + 4, n))
            H = A.T @ A + 1e-6 * np.eye(n)
            g = rng.normal(size=n)
            free = np.linalg.solve(H, g)
            lb, ub = -0.5 * np.abs(free) * rng.random(n), 0.5 * np.abs(free) * rng.random(n) + 1e-6
            lb[:2], ub[:2] = -1e30, 1e30  # unbounded rows, as the IK's base
            u, active = qp(H, g, lb, ub)
            ref = WholeBodyIK.bounded_step(H, g, lb.copy(), ub.copy())
            assert active
            assert np.abs(u - ref).max() < 1e-9 * max(1.0, np.abs(ref).max())
            grad = H @ u - g
            at_lb, at_ub = u <= lb + 1e-12, u >= ub - 1e-12
            inner = ~(at_lb | at_ub)
            assert np.all(u >= lb) and np.all(u <= ub)
            assert np.abs(grad[inner]).max(initial=0.0) < 1e-9
            assert np.all(grad[at_lb] >= -1e-9) and np.all(grad[at_ub] <= 1e-9)
            # inside the box it is the plain solve, and reports no active bound
            u, active = qp(H, g, np.full(n, -1e30), np.full(n, 1e30))
            assert not active and np.abs(u - free).max() < 1e-9 * max(1.0, np.abs(free).max())


def _config(ex, **kw):
    return IKConfig(
        ex.left_sole, ex.right_sole, ex.torso, posture=posture_of(ex.kinematics, ex.q_stand, ex.held_joints), **kw
    )


def _targets(kin, q_stand, left, right, torso, n, seed):
    """Reachable-ish targets around the stand: CoM, soles and (every other one) a full torso rotation moved."""
    kin.update(q_stand, jacobians=False)
    com, pl, pr = kin.com(), kin.placement(left).translation, kin.placement(right).translation
    Rt = kin.placement(torso).rotation
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        d = rng.normal(size=10) * [0.01, 0.01, 0.005, 0.01, 0.01, 0.003, 0.01, 0.01, 0.003, 0.05]
        out.append(
            IKTarget(
                com=com + d[:3],
                left_sole=sole_placement(pl[0] + d[3], pl[1] + d[4], pl[2] + abs(d[5]), d[9]),
                right_sole=sole_placement(pr[0] + d[6], pr[1] + d[7], pr[2] + abs(d[8]), 0.0),
                torso_rotation=Rt @ pin.exp3(np.array([0.0, 0.0, d[9]])) if i % 2 else None,
            )
        )
    return out


def _pairs(setup_or_example, **kw):
    ex = setup_or_example
    if hasattr(ex, "ik_config"):  # a RobotSetup
        cfg = dataclasses.replace(ex.ik_config(3), **kw)
        kin, frames = ex.kinematics, (ex.frames.left_sole, ex.frames.right_sole, ex.torso_frame)
    else:
        cfg, kin, frames = _config(ex, **kw), ex.kinematics, (ex.left_sole, ex.right_sole, ex.torso)
    py = WholeBodyIK(kin, cfg, ex.q_stand)
    nat = WholeBodyIK(kin, dataclasses.replace(cfg, backend="native"), ex.q_stand)
    return py, nat, kin, frames


@pytest.mark.parametrize(
    ("robot", "options", "tol"),
    [
        ("nao", {}, 1e-11),
        ("talos", {}, 1e-10),
        ("talos", {"posture_mode": "task"}, 1e-10),
        ("talos", {"max_joint_step": 0.004}, 1e-12),  # the step bounds bind: the box QP
    ],
)
def test_one_solve_from_the_same_start_equals_the_python_loop(robot, options, tol, request):
    ex = request.getfixturevalue(robot)
    py, nat, kin, frames = _pairs(ex, **options)
    constrained = 0
    for target in _targets(kin, ex.q_stand, *frames, n=12, seed=4):
        for iterations in (1, 3):
            py.reset(ex.q_stand)
            nat.reset(ex.q_stand)
            a, b = py.solve(target, iterations), nat.solve(target, iterations)
            # one step agrees to rounding; several compound it through the damped normal equations
            assert np.abs(a.q - b.q).max() < (tol if iterations == 1 else 100 * tol)
            assert np.abs(a.task_errors - b.task_errors).max() < 100 * tol
            assert (a.iterations, a.constrained_steps, a.converged) == (b.iterations, b.constrained_steps, b.converged)
            constrained += b.constrained_steps
    if "max_joint_step" in options or options.get("posture_mode") == "task":  # (the arms reach their limits)
        assert constrained > 0


def test_joint_limits_bind_in_the_native_loop_as_in_the_python_one(talos):
    py, nat, kin, frames = _pairs(talos)
    kin.update(talos.q_stand, jacobians=False)
    high = IKTarget(
        com=kin.com() + np.array([0.0, 0.0, 0.15]),
        left_sole=kin.placement(frames[0]),
        right_sole=kin.placement(frames[1]),
        torso_yaw=0.0,
    )
    for _ in range(6):
        a, b = py.solve(high), nat.solve(high)
        assert np.abs(a.q - b.q).max() < 1e-9
        assert a.constrained_steps == b.constrained_steps
    assert b.constrained_steps > 0 and {"leg_left_4_joint", "leg_right_4_joint"} <= set(b.report.at_limits)


def test_warm_started_sequence_with_extrapolation_tracks_the_python_loop(nao):
    py, nat, kin, frames = _pairs(nao)
    kin.update(nao.q_stand, jacobians=False)
    com, pl, pr = kin.com(), kin.placement(frames[0]).translation, kin.placement(frames[1]).translation
    for k in range(200):
        target = IKTarget(
            com=com + np.array([0.02 * np.sin(k / 30), 0.015 * np.sin(k / 20), 0.0]),
            left_sole=sole_placement(pl[0] + 0.01 * np.sin(k / 25), pl[1], max(0.0, 0.01 * np.sin(k / 10))),
            right_sole=sole_placement(pr[0], pr[1], 0.0),
        )
        a, b = py.solve(target), nat.solve(target)
        assert a.iterations == b.iterations and a.converged == b.converged
        assert np.abs(a.q - b.q).max() < 1e-12
    assert len(nat._history) == 2  # the extrapolation was in use


def test_a_copy_of_a_native_ik_continues_as_the_original(nao):
    _, nat, kin, frames = _pairs(nao)
    targets = _targets(kin, nao.q_stand, *frames, n=6, seed=8)
    for t in targets[:3]:
        nat.solve(t)
    twin = copy.deepcopy(nat)
    assert twin.kernel is not None and twin.kernel is not nat.kernel
    for t in targets[3:]:
        assert np.array_equal(nat.solve(t).q, twin.solve(t).q)


def test_native_compliance_torques_equal_the_python_ones(nao):
    py, nat, kin, frames = _pairs(nao)
    cf = ComplianceFeedforward(
        kin, nao.servo_stiffness, nao.frames.left_sole, nao.frames.right_sole, nao.coupled_joints
    )
    for i, target in enumerate(_targets(kin, nao.q_stand, *frames, n=6, seed=9)):
        a, b = py.solve(target), nat.solve(target)
        # the ZMP between the feet, and beyond either foot (its share clipped to all or nothing)
        com = target.com[:2]
        zmps = (
            com + np.array([0.01, -0.005 * i]),
            target.left_sole.translation[:2] + np.array([0.0, 0.05]),
            target.right_sole.translation[:2] - np.array([0.0, 0.05]),
        )
        for support, zmp in itertools.product(("left", "right", None), zmps):
            t_py = cf.torques(a.q, support, zmp, com, 9.81, 0.26, placed=py.robot.data)
            t_nat = cf.torques(b.q, support, zmp, com, 9.81, 0.26, placed=nat.kernel)
            assert np.abs(t_py - t_nat).max() < 1e-9 * np.abs(t_py).max()


def test_bad_backends_and_models_and_a_missing_module_get_clear_errors(talos, monkeypatch):
    with pytest.raises(ConfigError, match=r"IKConfig.backend.*'python', 'native'"):
        _config(talos, backend="gpu")
    with pytest.raises(ConfigError, match=r"walker.kernels.*'python', 'native'"):
        WalkerConfig(kernels="fast")
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.addJoint(j, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(ModelError, match="JointModelSpherical.*not supported by the native kernels"):
        native.native_model(model)
    monkeypatch.setitem(sys.modules, "walker._native", None)
    assert not native.available()
    with pytest.raises(ConfigError, match="make native"):
        WholeBodyIK(talos.kinematics, _config(talos, backend="native"), talos.q_stand)


def test_a_module_older_than_its_sources_is_refused(stale_native_module):
    import os

    built, fake = stale_native_module("ik.hpp")
    with pytest.raises(ConfigError, match=r"older than their sources \(ik.hpp\).*make native"):
        native.load()
    os.utime(built, (3000.0, 3000.0))
    assert native.load() is fake


def test_prismatic_and_unaligned_joints_equal_pinocchio():
    # a free-flyer with a prismatic, an unaligned revolute and an unaligned prismatic joint, bodies on each
    model = pin.Model()
    rng = np.random.default_rng(21)

    def placement():
        return pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))

    model.appendBodyToJoint(0, pin.Inertia.Random(), pin.SE3.Identity())  # a body fixed to the world
    j = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    for joint in (
        pin.JointModelPZ(),
        pin.JointModelRevoluteUnaligned(*(rng.normal(size=3) / np.linalg.norm(rng.normal(size=3)))),
        pin.JointModelPrismaticUnaligned(np.array([0.6, 0.0, 0.8])),
        pin.JointModelRY(),
    ):
        model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
        j = model.addJoint(j, joint, placement(), f"j{j}")
    model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    model.addFrame(pin.Frame("tip", j, placement(), pin.FrameType.OP_FRAME))
    d = model.createData()
    kin = native.load().Kinematics(native.native_model(model))
    for _ in range(5):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        pin.computeJointJacobians(model, d, q)
        pin.jacobianCenterOfMass(model, d, False)
        pin.updateFramePlacements(model, d)
        kin.forward(q)
        fid = model.getFrameId("tip")
        assert np.abs(kin.frame_placement(fid)[1] - d.oMf[fid].translation).max() < 1e-12
        assert (
            np.abs(kin.frame_jacobian(fid) - pin.getFrameJacobian(model, d, fid, pin.LOCAL_WORLD_ALIGNED)).max() < 1e-12
        )
        assert np.abs(kin.com_jacobian() - d.Jcom).max() < 1e-12
        assert np.abs(kin.com() - d.com[0]).max() < 1e-12
        zero = np.zeros(model.nv)
        tau = pin.rnea(model, d, q, zero, zero)
        no_loads = np.zeros((0, 3))
        assert (
            np.abs(kin.static_forces(model.gravity.linear, np.zeros(0, dtype=np.int32), no_loads, no_loads) - tau).max()
            < 1e-12
        )


def test_a_non_finite_target_gives_non_finite_joints_not_a_hang(nao):
    _, nat, kin, frames = _pairs(nao)
    target = _targets(kin, nao.q_stand, *frames, n=1, seed=3)[0]
    bad = IKTarget(com=np.array([np.nan, 0.0, 0.2]), left_sole=target.left_sole, right_sole=target.right_sole)
    result = nat.solve(bad)
    assert not result.converged and not np.all(np.isfinite(result.joint_targets))
    # the closed loop turns that into a "diverged" run (walker.sim.closed_loop); a fresh warm start recovers
    nat.reset(nao.q_stand)
    assert nat.solve(target, 10).converged


def test_log3_and_exp3_equal_pinocchio_at_small_ordinary_and_near_half_turn_angles():
    mod = native.load()
    rng = np.random.default_rng(17)
    for angle in (
        0.0,
        1e-9,
        1e-5,
        1e-4,
        0.3,
        1.5707,
        1.5709,
        2.0,
        3.0,
        np.pi - 1e-3,
        np.pi - 1e-5,
        np.pi - 1e-7,
        np.pi,
    ):
        for _ in range(6):
            axis = rng.normal(size=3)
            w = angle * axis / np.linalg.norm(axis)
            R = pin.exp3(w)
            assert np.abs(mod.exp3(w) - R).max() < 1e-15
            v = mod.log3(R)
            assert np.abs(pin.exp3(v) - R).max() < 1e-14
            if angle < np.pi:  # at a half turn +w and -w are the same rotation
                assert np.abs(v - w).max() < 1e-14  # the rotation vector itself, near a half turn too
                assert np.abs(v - pin.log3(R)).max() < 1e-12
    assert np.isnan(mod.log3(np.full((3, 3), np.nan))).all()
