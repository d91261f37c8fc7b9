"""Whole-body IK on example-robot-data humanoids: convergence, limits, exact couplings, step solver."""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
import pytest

from walker.errors import ConfigError
from walker.kinematics import IKConfig, IKTarget, WholeBodyIK, example_robot, posture_of, upright

HIP_YAWS = ("leg_left_1_joint", "leg_right_1_joint")


@pytest.fixture(scope="module")
def talos():
    return example_robot("talos")


@pytest.fixture(scope="module")
def romeo():
    return example_robot("romeo")


def config_for(ex, **kw):
    return IKConfig(
        ex.left_sole,
        ex.right_sole,
        ex.torso,
        posture=posture_of(ex.kinematics, ex.q_stand, ex.held_joints),
        **kw,
    )


def legs_moved(ex, rng, scale=0.08, equal=()):
    """A configuration near the stance with only base and legs moved (arms stay in the held posture)."""
    rb = ex.kinematics
    v = np.zeros(rb.model.nv)
    v[:6] = rng.normal(scale=0.02, size=6)
    for i, j in enumerate(rb.joint_names):
        if j not in ex.held_joints:
            v[6 + i] = rng.normal(scale=scale)
    for a, b in equal:
        v[6 + rb.joint_index(b)] = v[6 + rb.joint_index(a)]
    q = pin.integrate(rb.model, ex.q_stand, v)
    return np.clip(q, rb.model.lowerPositionLimit, rb.model.upperPositionLimit)


def target_of(ex, q):
    rb = ex.kinematics
    rb.update(q, jacobians=False)
    return IKTarget(
        com=rb.com(),
        left_sole=rb.placement(ex.left_sole),
        right_sole=rb.placement(ex.right_sole),
        torso_rotation=rb.placement(ex.torso).rotation,
    )


def within_limits(rb, q):
    return np.all(q[7:] >= rb.lower_limits) and np.all(q[7:] <= rb.upper_limits)


@pytest.mark.parametrize(("name", "mode"), [("talos", "fixed"), ("talos", "task"), ("romeo", "fixed")])
def test_converges_to_reachable_targets_from_a_nearby_start_in_a_few_ticks(name, mode, request):
    ex = request.getfixturevalue(name)
    rng = np.random.default_rng(11)
    for _ in range(3):
        target = target_of(ex, legs_moved(ex, rng))
        ik = WholeBodyIK(ex.kinematics, config_for(ex, posture_mode=mode), ex.q_stand)
        total = 0
        for _tick in range(4):  # warm-started control ticks of at most 3 iterations each
            res = ik.solve(target)
            total += res.report.iterations
            if res.report.converged:
                break
        r = res.report
        assert r.converged and total <= 8
        assert r.com_error < 1e-6 and r.left_position_error < 1e-6 and r.right_position_error < 1e-6
        assert r.left_orientation_error < 1e-6 and r.right_orientation_error < 1e-6 and r.torso_error < 1e-6
        assert within_limits(ex.kinematics, res.q)
        # what the report says is what the configuration does
        rb = ex.kinematics
        rb.update(res.q, jacobians=False)
        assert np.linalg.norm(rb.com() - target.com) == pytest.approx(r.com_error, abs=1e-15)
        assert res.targets_by_name()[rb.joint_names[3]] == res.q[10]
        # converged: the next tick takes no step and keeps the solution
        again = ik.solve(target)
        assert again.report.iterations == 0 and np.array_equal(again.q, res.q)
        held = [7 + rb.joint_index(j) for j in ex.held_joints]
        if mode == "fixed":  # held joints are not variables: their targets are the posture, exactly
            assert np.array_equal(res.q[held], ex.q_stand[held]) and r.posture_error == 0.0
            assert ik.n_reduced == rb.model.nv - len(held)
        else:
            assert ik.n_reduced == rb.model.nv and r.posture_error < 1e-6


def test_synthetic_coupling_is_exact_at_every_iterate(talos):
    rb = talos.kinematics
    rng = np.random.default_rng(5)
    q_star = legs_moved(talos, rng, equal=[HIP_YAWS])
    ia, ib = (7 + rb.joint_index(j) for j in HIP_YAWS)
    assert q_star[ia] == q_star[ib] != 0.0
    target = target_of(talos, q_star)
    start = talos.q_stand.copy()
    start[ib] += 0.05  # an inconsistent warm start: reset imposes the coupling
    ik = WholeBodyIK(rb, config_for(talos, coupled_joints=(HIP_YAWS,)), start)
    assert ik.q[ia] == ik.q[ib]
    assert ik.n_reduced == rb.model.nv - len(talos.held_joints) - 1
    for _ in range(8):
        res = ik.solve(target, max_iterations=1)
        assert res.q[ia] == res.q[ib]  # bit for bit
    assert res.report.converged and res.report.com_error < 1e-6
    # coupled to the other leg, a hip yaw the target does not share cannot be reached exactly
    q_bad = q_star.copy()
    q_bad[ib] += 0.1
    ik.reset(talos.q_stand)
    res = ik.solve(target_of(talos, q_bad), max_iterations=20)
    assert not res.report.converged and res.q[ia] == res.q[ib]


def test_reduced_jacobians_match_finite_differences_in_reduced_coordinates(talos):
    rb = talos.kinematics
    ik = WholeBodyIK(
        rb,
        config_for(talos, coupled_joints=(HIP_YAWS,)),
        legs_moved(talos, np.random.default_rng(2), equal=[HIP_YAWS]),
    )
    q = ik.q
    rb.update(q)
    J = np.vstack([rb.com_jacobian(), rb.frame_jacobian(talos.left_sole), rb.frame_jacobian(talos.right_sole)])
    Jr = ik.reduce(J)
    M0 = [rb.placement(talos.left_sole), rb.placement(talos.right_sole)]

    def f(qq):
        rb.update(qq, jacobians=False)
        out = [rb.com()]
        for frame, M in zip((talos.left_sole, talos.right_sole), M0, strict=True):
            P = rb.placement(frame)
            out += [P.translation, pin.log3(P.rotation @ M.rotation.T)]
        return np.concatenate(out)

    h = 1e-6
    fd = np.zeros_like(Jr)
    for k in range(ik.n_reduced):
        u = np.zeros(ik.n_reduced)
        u[k] = h
        fd[:, k] = (f(pin.integrate(rb.model, q, ik.expand(u))) - f(pin.integrate(rb.model, q, ik.expand(-u)))) / (
            2 * h
        )
    assert np.max(np.abs(Jr - fd)) < 1e-6


def test_joint_limits_hold_when_the_target_is_out_of_reach(talos):
    rb = talos.kinematics
    rb.update(talos.q_stand, jacobians=False)
    base = target_of(talos, talos.q_stand)
    # CoM 15 cm higher than the stance allows with straight legs: the knees stop at their limit
    high = IKTarget(
        com=base.com + np.array([0.0, 0.0, 0.15]),
        left_sole=base.left_sole,
        right_sole=base.right_sole,
        torso_yaw=0.0,
    )
    ik = WholeBodyIK(rb, config_for(talos), talos.q_stand)
    for _ in range(10):
        res = ik.solve(high)
        assert within_limits(rb, res.q)
    assert not res.report.converged and res.report.constrained_steps > 0
    assert {"leg_left_4_joint", "leg_right_4_joint"} <= set(res.report.at_limits)
    # with a margin, the solution keeps clear of the limits
    ik = WholeBodyIK(rb, config_for(talos, limit_margin=0.05), talos.q_stand)
    for _ in range(10):
        res = ik.solve(high)
    knee = res.q[7 + rb.joint_index("leg_left_4_joint")]
    assert knee == pytest.approx(rb.lower_limits[rb.joint_index("leg_left_4_joint")] + 0.05, abs=1e-9)


def test_unconstrained_fast_path_equals_the_bounded_qp_and_the_qp_is_optimal(talos):
    rb = talos.kinematics
    target = target_of(talos, legs_moved(talos, np.random.default_rng(9)))
    ik = WholeBodyIK(rb, config_for(talos), talos.q_stand)
    goal = (
        target.com,
        target.left_sole.translation,
        target.left_sole.rotation,
        target.right_sole.translation,
        target.right_sole.rotation,
        target.torso(),
    )
    _, _, (H, g), cost = ik._residuals(goal, with_jacobians=True)
    H = H + (ik.config.damping + ik.config.lm_damping * cost) * np.eye(len(g))
    free = np.linalg.solve(H, g)
    wide = ik.bounded_step(H, g, np.full(len(g), -1e3), np.full(len(g), 1e3))
    assert np.allclose(free, wide, atol=1e-10)
    # tight bounds: the QP solution satisfies the KKT conditions of the box-constrained problem
    lb, ub = -0.3 * np.abs(free), 0.3 * np.abs(free) + 1e-4
    u = ik.bounded_step(H, g, lb, ub)
    grad = H @ u - g
    at_lb, at_ub = np.isclose(u, lb, atol=1e-9), np.isclose(u, ub, atol=1e-9)
    inner = ~(at_lb | at_ub)
    assert np.all(u >= lb) and np.all(u <= ub) and at_lb.sum() + at_ub.sum() > 0
    assert np.max(np.abs(grad[inner])) < 1e-8
    assert np.all(grad[at_lb] >= -1e-8) and np.all(grad[at_ub] <= 1e-8)


def test_torso_targets_full_orientation_yaw_only_or_upright_with_free_yaw(talos):
    from walker.kinematics import sole_placement

    t = IKTarget(com=np.zeros(3), left_sole=sole_placement(0, 0.1, 0, 3.0), right_sole=sole_placement(0, 0, 0, -3.0))
    assert t.torso() is None  # upright, yaw free
    assert np.allclose(IKTarget(np.zeros(3), t.left_sole, t.right_sole, torso_yaw=0.2).torso(), upright(0.2))
    # on talos (independent hip yaws) a prescribed torso yaw is met exactly; left free it stays where it was
    rb = talos.kinematics
    base = target_of(talos, talos.q_stand)
    for yaw in (0.15, None):
        target = IKTarget(base.com, base.left_sole, base.right_sole, torso_yaw=yaw)
        ik = WholeBodyIK(rb, config_for(talos), talos.q_stand)
        res = ik.solve(target, max_iterations=10)
        rb.update(res.q, jacobians=False)
        R = rb.placement(talos.torso).rotation
        assert res.report.converged and res.report.torso_error < 1e-8
        assert np.arctan2(R[1, 0], R[0, 0]) == pytest.approx(0.0 if yaw is None else yaw, abs=1e-8)
        assert np.allclose(R[:, 2], [0, 0, 1], atol=1e-8)  # upright


def test_config_errors_name_the_bad_field(talos):
    rb = talos.kinematics
    with pytest.raises(ConfigError, match=r"unknown frame 'l_sole'; valid frames: "):
        WholeBodyIK(rb, IKConfig("l_sole", talos.right_sole, talos.torso), talos.q_stand)
    with pytest.raises(ConfigError, match=r"unknown joint 'LHipYawPitch'; valid joints: leg_left_1_joint"):
        WholeBodyIK(rb, config_for(talos, coupled_joints=(("LHipYawPitch", "leg_right_1_joint"),)), talos.q_stand)
    with pytest.raises(ConfigError, match=r"IKConfig.max_iterations = 0; valid range is integers >= 1"):
        config_for(talos, max_iterations=0)
    with pytest.raises(ConfigError, match=r"IKConfig.weight_com = -1 is out of range"):
        config_for(talos, weight_com=-1)
    with pytest.raises(ConfigError, match="coupled to itself"):
        config_for(talos, coupled_joints=(("a", "a"),))
    with pytest.raises(
        ConfigError, match=r"posture_mode = 'soft' is not a valid choice; valid choices: 'fixed', 'task'"
    ):
        config_for(talos, posture_mode="soft")
    with pytest.raises(ConfigError, match="holds coupled joints at different angles"):
        WholeBodyIK(
            rb,
            IKConfig(
                talos.left_sole,
                talos.right_sole,
                talos.torso,
                coupled_joints=(HIP_YAWS,),
                posture=((HIP_YAWS[0], 0.0), (HIP_YAWS[1], 0.1)),
            ),
            talos.q_stand,
        )
    with pytest.raises(ConfigError, match="empty joint range"):
        WholeBodyIK(rb, config_for(talos, limit_margin=2.0), talos.q_stand)


def test_print_the_cost_of_one_ik_iteration_on_talos(talos, capsys):
    """A quick measurement (not a timed test): one warm-started iteration on talos, in microseconds."""
    rb = talos.kinematics
    cfg = config_for(talos, coupled_joints=(HIP_YAWS,))
    target = target_of(talos, legs_moved(talos, np.random.default_rng(4), equal=[HIP_YAWS]))
    ik = WholeBodyIK(rb, cfg, talos.q_stand)
    n, best = 50, np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _k in range(n):
            ik.reset(talos.q_stand)
            res = ik.solve(target, max_iterations=1)
        t1 = time.perf_counter()
        for _k in range(n):
            ik.reset(talos.q_stand)
            ik.solve(target, max_iterations=0)
        best = min(best, ((t1 - t0) - (time.perf_counter() - t1)) / n)
    assert res.report.iterations == 1
    with capsys.disabled():
        print(f"\n[IK] talos ({rb.model.nv} dofs, {ik.n_reduced} reduced): one iteration {best * 1e6:.0f} us")


def test_reduce_equals_the_fancy_index_and_add_at_form_layout_included(talos):
    # J M by column gathers and adds, bit for bit and column-major like J[:, cols]: the normal equations' BLAS
    # products round differently for a row-major copy
    rb = talos.kinematics
    ik = WholeBodyIK(rb, config_for(talos, coupled_joints=(HIP_YAWS,)), talos.q_stand)
    J = np.random.default_rng(2).normal(size=(18, rb.model.nv))
    naive = J[:, ik._cols]
    np.add.at(naive.T, ik._dep_red, J[:, 6 + ik._dependents].T)
    fast = ik.reduce(J)
    assert len(ik._dependents) == 1 and np.array_equal(fast, naive)
    assert fast.flags.f_contiguous == naive.flags.f_contiguous
    assert np.array_equal(fast.T @ fast, naive.T @ naive)


def _plain_errors(ik, goal):
    """The task errors in plain numpy form (the reference of WholeBodyIK._task_errors)."""
    rb = ik.robot
    c, pl, Rl, pr, Rr, Rt = goal
    Ml, Mr, Mt = (rb.placement(f) for f in (ik._fid_l, ik._fid_r, ik._fid_t))
    if Rt is None:
        z = Mt.rotation[:, 2]
        sin_tilt = np.hypot(z[0], z[1])
        k = np.arctan2(sin_tilt, z[2]) / sin_tilt if sin_tilt > 1e-15 else 1.0
        torso = np.array([k * z[1], -k * z[0], 0.0])
    else:
        torso = pin.log3(Rt @ Mt.rotation.T)
    return np.concatenate(
        [
            c - rb.com(),
            pl - Ml.translation,
            pin.log3(Rl @ Ml.rotation.T),
            pr - Mr.translation,
            pin.log3(Rr @ Mr.rotation.T),
            torso,
        ]
    )


@pytest.mark.parametrize("torso", ["rotation", "free"])
def test_fast_task_errors_projection_and_step_bounds_equal_their_plain_forms(talos, torso):
    rb = talos.kinematics
    ik = WholeBodyIK(rb, config_for(talos, coupled_joints=(HIP_YAWS,)), talos.q_stand)
    rng = np.random.default_rng(5)
    for i in range(5):
        t = target_of(talos, legs_moved(talos, rng, equal=[HIP_YAWS]))
        Rt = t.torso_rotation if torso == "rotation" else None
        goal = (
            t.com,
            t.left_sole.translation,
            t.left_sole.rotation,
            t.right_sole.translation,
            t.right_sole.rotation,
            Rt,
        )
        ik._q = legs_moved(talos, rng, scale=0.3)
        if i == 3:
            rb.data = rb.model.createData()  # the IK's live views must follow to a new data
        for jac in (True, False):
            e, v = ik._task_errors(ik._goal_lists(goal), with_jacobians=jac)
            plain = _plain_errors(ik, goal)
            assert np.array_equal(e, plain) and v == plain.tolist()
            assert ik._converged(v) == ik._converged(e)
        # _project: np.clip of the free joints, held angles, coupled copies
        joints = ik._q[7:] + rng.normal(scale=2.0, size=rb.n_joints)
        joints[3] = np.nan
        plain = joints.copy()
        plain[ik._held] = ik._held_value
        plain[ik._reps] = np.clip(plain[ik._reps], ik._lo, ik._hi)
        plain[ik._dependents] = plain[ik._dep_rep]
        ik._project(joints)
        assert np.array_equal(joints, plain, equal_nan=True)
        # solve_step's bound buffers are step_bounds()
        H = np.eye(ik.n_reduced)
        ik.solve_step(H, rng.normal(scale=1e-3, size=ik.n_reduced), 0.0)
        lb, ub = ik.step_bounds()
        assert np.array_equal(ik._lb_buf, lb) and np.array_equal(ik._ub_buf, ub)


def test_expand_equals_the_scatter_form(talos):
    rb = talos.kinematics
    ik = WholeBodyIK(rb, config_for(talos, coupled_joints=(HIP_YAWS,)), talos.q_stand)
    u = np.random.default_rng(6).normal(size=ik.n_reduced)
    plain = np.zeros(rb.model.nv)
    plain[ik._cols] = u
    plain[6 + ik._dependents] = u[ik._dep_red]
    assert len(ik._held) > 0 and len(ik._dependents) == 1
    assert np.array_equal(ik.expand(u), plain) and not np.signbit(ik.expand(u)[6 + ik._held]).any()


def test_result_com_error_is_the_report_block_norm(talos):
    ik = WholeBodyIK(talos.kinematics, config_for(talos), talos.q_stand)
    rng = np.random.default_rng(8)
    for _ in range(5):
        res = ik.solve(target_of(talos, legs_moved(talos, rng)), max_iterations=1)
        assert res.com_error == res.report.com_error > 0.0
