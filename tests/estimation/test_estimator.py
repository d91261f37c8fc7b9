"""Estimation on talos with synthetic FSR frames: exact recovery of CoM and ZMP from synthetic sensor
records."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from walker.errors import ConfigError
from walker.estimation import EstimatorConfig, FilteredDifference, SensorFrames, StateEstimator
from walker.interfaces import FSR_ORDER, SensorRecord
from walker.kinematics import RobotKinematics
from walker.model.joint_map import quat_wxyz_to_matrix

from .talos_fsrs import talos_with_fsrs

# FSRs on a rectangle of the sole (sole frame): centre X0 ahead of the ankle, half-sizes A (x), B (y)
X0, A, B = 0.02, 0.09, 0.05
FSR_XY = {"FL": (X0 + A, B), "FR": (X0 + A, -B), "RL": (X0 - A, B), "RR": (X0 - A, -B)}


@pytest.fixture(scope="module")
def talos():
    ex, model = talos_with_fsrs(FSR_XY)
    # an IMU mounted at an angle on the torso: the base orientation must undo the mounting rotation
    imu = model.frames[model.getFrameId("imu_link")]
    mount = pin.SE3(pin.utils.rpyToMatrix(0.3, -0.2, 1.0), np.array([0.01, -0.02, 0.03]))
    model.addFrame(
        pin.Frame(
            "imu_mounted",
            imu.parentJoint,
            model.getFrameId("imu_link"),
            imu.placement * mount,
            pin.FrameType.OP_FRAME,
        )
    )
    return ex, RobotKinematics(model)


def frames(ex):
    return SensorFrames(
        "imu_mounted",
        ex.left_sole,
        ex.right_sole,
        tuple(f"left_fsr_{n}" for n in FSR_ORDER),
        tuple(f"right_fsr_{n}" for n in FSR_ORDER),
    )


def true_configuration(ex, rb, rng):
    """A stance configuration with a tilted, turned, displaced base and perturbed joints."""
    v = np.concatenate(
        [
            rng.normal(scale=0.05, size=3),
            rng.normal(scale=0.05, size=2),
            [rng.uniform(-3, 3)],
            rng.normal(scale=0.1, size=rb.n_joints),
        ]
    )
    q = pin.integrate(rb.model, ex.q_stand, v)
    return np.clip(q, rb.model.lowerPositionLimit, rb.model.upperPositionLimit)


def forces_for_cop(F, u, v):
    """FSR forces (FSR_ORDER) of total F whose CoP is (u, v) from the rectangle centre (bilinear split)."""
    wf, wr = 0.5 * (1 + u / A), 0.5 * (1 - u / A)
    wl, wri = 0.5 * (1 + v / B), 0.5 * (1 - v / B)
    return F * np.array([wf * wl, wf * wri, wr * wl, wr * wri])


def record(rb, q, t=0.0, fl=(0, 0, 0, 0), fr=(0, 0, 0, 0), order=None):
    rb.update(q, jacobians=False)
    R = rb.placement("imu_mounted").rotation
    quat = pin.Quaternion(R)
    names = rb.joint_names if order is None else tuple(rb.joint_names[i] for i in order)
    qj = q[7:] if order is None else q[7:][order]
    return SensorRecord(
        t,
        names,
        qj.copy(),
        np.zeros(len(names)),
        np.array([quat.w, quat.x, quat.y, quat.z]),
        np.zeros(3),
        np.zeros(3),
        np.asarray(fl, float),
        np.asarray(fr, float),
    )


def world_point(rb, q, frame, local):
    rb.update(q, jacobians=False)
    return rb.placement(frame).act(np.asarray(local, float))


@pytest.mark.parametrize("support", ["left", "right"])
def test_com_and_zmp_are_recovered_exactly_from_synthetic_sensors(talos, support):
    ex, rb = talos
    rng = np.random.default_rng(1 if support == "left" else 2)
    for _ in range(5):
        q = true_configuration(ex, rb, rng)
        rb.update(q, jacobians=False)
        com_true = rb.com()
        p_l, p_r = rb.placement(ex.left_sole).translation, rb.placement(ex.right_sole).translation
        # known CoPs in each sole (relative to the FSR rectangle centre) and known loads
        (ul, vl), (ur, vr) = rng.uniform(-0.8, 0.8, size=(2, 2)) * [A, B]
        F_l, F_r = (300.0, 500.0) if support == "right" else (600.0, 150.0)
        rec = record(
            rb,
            q,
            fl=forces_for_cop(F_l, ul, vl),
            fr=forces_for_cop(F_r, ur, vr),
            order=rng.permutation(rb.n_joints),
        )
        est = StateEstimator(rb, EstimatorConfig(frames(ex)), p_l, p_r).update(rec)
        assert est.support == support
        assert np.max(np.abs(est.com - com_true)) < 1e-9
        assert np.max(np.abs(est.q[:3] - q[:3])) < 1e-9
        cop_l = world_point(rb, q, ex.left_sole, (X0 + ul, vl, 0.0))
        cop_r = world_point(rb, q, ex.right_sole, (X0 + ur, vr, 0.0))
        zmp_true = (F_l * cop_l + F_r * cop_r)[:2] / (F_l + F_r)
        assert np.max(np.abs(est.zmp.left.cop - cop_l)) < 1e-9
        assert np.max(np.abs(est.zmp.right.cop - cop_r)) < 1e-9
        assert np.max(np.abs(est.zmp.zmp - zmp_true)) < 1e-9
        assert est.zmp.total_force == pytest.approx(F_l + F_r)
        assert np.array_equal(est.y_x, [est.com[0], est.zmp.zmp[0]])
        assert np.array_equal(est.plane("y"), [est.com[1], est.zmp.zmp[1]])
        assert np.allclose(est.soles["left"][:3, 3], p_l, atol=1e-9)


def test_airborne_robot_has_no_zmp_and_one_loaded_foot_gives_its_cop(talos):
    ex, rb = talos
    q = ex.q_stand
    rb.update(q, jacobians=False)
    p_l, p_r = rb.placement(ex.left_sole).translation, rb.placement(ex.right_sole).translation
    est = StateEstimator(rb, EstimatorConfig(frames(ex)), p_l, p_r, initial_support="right")
    e = est.update(record(rb, q, fl=np.zeros(4), fr=[0.1, 0.1, 0.1, 0.1]))
    assert e.zmp.zmp is None and not e.zmp.in_contact and e.plane("x") is None and e.y_y is None
    assert e.support == "right" and not e.zmp.left.in_contact
    assert np.max(np.abs(e.com - rb.com_at(q))) < 1e-9  # the CoM is still measured
    # negative (noise) readings are clipped; the left foot carries everything
    e = est.update(record(rb, q, t=0.01, fl=forces_for_cop(400.0, 0.01, -0.02), fr=[-0.3, 0.0, 0.0, 0.0]))
    cop = world_point(rb, q, ex.left_sole, (X0 + 0.01, -0.02, 0.0))
    assert e.zmp.right.force == 0.0 and e.zmp.right.cop is None
    assert np.max(np.abs(e.zmp.zmp - cop[:2])) < 1e-9
    with pytest.raises(ConfigError, match="axis = 'z' is not a valid choice"):
        e.plane("z")


def test_support_switch_keeps_the_estimate_continuous_and_anchors_the_new_foot(talos):
    ex, rb = talos
    q = ex.q_stand
    rb.update(q, jacobians=False)
    p_l, p_r = rb.placement(ex.left_sole).translation, rb.placement(ex.right_sole).translation
    # the left anchor is off by 5 mm: everything is shifted by it, and the right anchor inherits the shift
    off = np.array([0.005, -0.002, 0.0])
    est = StateEstimator(rb, EstimatorConfig(frames(ex)), p_l + off, p_r)
    shares = [0.9, 0.7, 0.55, 0.45, 0.41, 0.39, 0.3, 0.45, 0.55, 0.61]
    sup, coms = [], []
    for k, s in enumerate(shares):
        e = est.update(
            record(rb, q, t=0.01 * k, fl=forces_for_cop(800 * s, 0, 0), fr=forces_for_cop(800 * (1 - s), 0, 0))
        )
        sup.append(e.support)
        coms.append(e.com)
    # hysteresis: switches to the right below 0.4, back to the left above 0.6 only
    assert sup == ["left"] * 5 + ["right"] * 4 + ["left"]
    assert np.allclose(est.anchors["right"], p_r + off, atol=1e-9)
    assert np.max(np.abs(np.array(coms) - (rb.com_at(q) + off))) < 1e-9
    assert np.max(np.abs(e.com_velocity)) < 1e-9  # standing still, the switch did not create a velocity
    # an explicit support position (from the plan) overrides the anchor
    e = est.update(record(rb, q, t=0.2, fl=forces_for_cop(800, 0, 0), fr=np.zeros(4)), p_world_support=p_l)
    assert np.max(np.abs(e.com - rb.com_at(q))) < 1e-9 and np.array_equal(est.anchors["left"], p_l)


def _yawed(rec: SensorRecord, delta: float) -> SensorRecord:
    """``rec`` with its IMU orientation turned by ``delta`` about the world z axis (an orientation error)."""
    R = pin.utils.rpyToMatrix(0.0, 0.0, delta) @ quat_wxyz_to_matrix(rec.imu_quat)
    quat = pin.Quaternion(R)
    return dataclasses.replace(rec, imu_quat=np.array([quat.w, quat.x, quat.y, quat.z]))


def test_leg_odometry_chains_the_mean_offset_of_the_planted_double_support(talos):
    ex, rb = talos
    q = ex.q_stand
    rb.update(q, jacobians=False)
    p_l, p_r = rb.placement(ex.left_sole).translation.copy(), rb.placement(ex.right_sole).translation.copy()
    # the reported orientation as it is (no filter): each tick's yaw error reaches the offset it measures
    config = EstimatorConfig(frames(ex), orientation_time_constant=0.0)
    est = StateEstimator(rb, config, p_l, p_r, initial_support="left")
    d = 0.01  # [rad] IMU yaw error of a tick: the reconstruction turns about the support sole by it
    # (load share of the left foot, IMU yaw error): the right foot touches down with 5 and 15 % of the load (not
    # planted: left out whatever their error), carries 25-61 % (planted, averaged), and takes the support at 39 %
    ticks = [(1.0, 0.0), (0.95, 20 * d), (0.85, -20 * d), (0.75, d), (0.6, -d), (0.5, d), (0.45, -d), (0.39, d)]
    for k, (share, yaw) in enumerate(ticks):
        rec = record(
            rb, q, t=0.01 * k, fl=forces_for_cop(800 * share, 0, 0), fr=forces_for_cop(800 * (1 - share), 0, 0)
        )
        e = est.update(_yawed(rec, yaw))
    assert e.support == "right" and e.support_changed
    # the mean of 3 offsets turned by +d and 2 by -d: cos d v + sin(d) / 5 (z x v)
    v = p_r - p_l
    mean = np.cos(d) * v + np.sin(d) / 5 * np.array([-v[1], v[0], 0.0])
    expected = p_l + mean
    expected[2] = 0.0
    assert np.allclose(est.odometry["right"], expected, atol=1e-9)
    # the switching tick alone (the continuity anchor) is off by the whole turn: 5x more in the plane
    single = p_l + np.cos(d) * v + np.sin(d) * np.array([-v[1], v[0], 0.0])
    assert np.allclose(est.anchors["right"][:2], single[:2], atol=1e-9)
    err_odo = np.hypot(*(est.odometry["right"] - p_r)[:2])
    err_single = np.hypot(*(single - p_r)[:2])
    assert err_odo < err_single / 4
    # a switch onto one foot alone (no planted double support before it) chains that tick's offset
    est = StateEstimator(rb, config, p_l, p_r, initial_support="left")
    est.update(record(rb, q, t=0.0, fl=forces_for_cop(800, 0, 0)))
    e = est.update(_yawed(record(rb, q, t=0.01, fr=forces_for_cop(800, 0, 0)), d))
    assert e.support == "right" and np.allclose(est.odometry["right"][:2], single[:2], atol=1e-9)
    with pytest.raises(ConfigError, match=r"odometry_min_share = 0.5 is out of range"):
        EstimatorConfig(frames(ex), odometry_min_share=0.5)


def test_com_velocity_is_the_filtered_difference_of_the_measured_com(talos):
    ex, rb = talos
    rb.update(ex.q_stand, jacobians=False)
    M_l = rb.placement(ex.left_sole)
    est = StateEstimator(
        rb,
        # the record's gyro is zero while the body turns: the exact orientation, unfiltered
        EstimatorConfig(frames(ex), com_velocity_cutoff=8.0, orientation_time_constant=0.0),
        M_l.translation,
        rb.placement(ex.right_sole).translation,
        initial_support="left",
    )
    ref = FilteredDifference(8.0)
    knee = 7 + rb.joint_index("leg_left_4_joint")
    for k in range(30):
        t = 0.01 * k
        q = ex.q_stand.copy()
        q[knee] += 0.3 * np.sin(2 * t)  # the body moves over the fixed left foot
        # place the base so that the left sole keeps its pose
        q[:7] = ex.q_stand[:7]
        rb.update(q, jacobians=False)
        M_b = M_l * rb.placement(ex.left_sole).inverse() * rb.placement("base_link")
        q[:3], q[3:7] = M_b.translation, pin.Quaternion(M_b.rotation).coeffs()
        com_true = rb.com_at(q)
        e = est.update(record(rb, q, t=t, fl=forces_for_cop(800, 0, 0)))
        assert np.max(np.abs(e.com - com_true)) < 1e-9
        assert np.allclose(e.com_velocity, ref.update(t, com_true), atol=1e-7)


def test_configuration_errors_name_what_is_wrong(talos):
    ex, rb = talos
    with pytest.raises(ConfigError, match=r"left_fsr needs 4 frame names in the order FL, FR, RL, RR; got 3"):
        SensorFrames("imu_link", "a", "b", ("x", "y", "z"), ("1", "2", "3", "4"))  # type: ignore[arg-type]
    bad = SensorFrames("imu", ex.left_sole, ex.right_sole, frames(ex).left_fsr, frames(ex).right_fsr)
    with pytest.raises(ConfigError, match=r"unknown frame 'imu'; valid frames: universe"):
        StateEstimator(rb, EstimatorConfig(bad), np.zeros(3), np.zeros(3))
    est = StateEstimator(rb, EstimatorConfig(frames(ex)), np.zeros(3), np.zeros(3))
    rec = record(rb, ex.q_stand)
    short = SensorRecord(
        0.0,
        rec.joint_names[:-2],
        rec.q[:-2],
        rec.dq[:-2],
        rec.imu_quat,
        rec.imu_gyro,
        rec.imu_acc,
        rec.fsr_left,
        rec.fsr_right,
    )
    with pytest.raises(ConfigError, match=r"lacks 2 joint\(s\) of the model: head_1_joint, head_2_joint"):
        est.update(short)
    with pytest.raises(ConfigError, match=r"support_hysteresis = 0.5 is out of range"):
        EstimatorConfig(frames(ex), support_hysteresis=0.5)
    zero_imu = StateEstimator(rb, EstimatorConfig(frames(ex), orientation_time_constant=0.0), np.zeros(3), np.zeros(3))
    with pytest.raises(ConfigError, match=r"quaternion \[0\.0+, 0\.0+, 0\.0+, 0\.0+\] cannot be normalised"):
        zero_imu.update(dataclasses.replace(rec, imu_quat=np.zeros(4)))
    with pytest.raises(ConfigError, match=r"quaternion must have 4 entries \(w, x, y, z\), got shape \(3,\)"):
        zero_imu.update(dataclasses.replace(rec, imu_quat=np.ones(3)))


def test_floating_base_returns_world_points_on_the_feet_and_elsewhere(talos):
    from walker.estimation import FloatingBaseEstimator

    ex, rb = talos
    q = true_configuration(ex, rb, np.random.default_rng(8))
    names = ("left_fsr_FL", "imu_link", "right_fsr_RR", "torso_2_link", "left_fsr_RR")
    rb.update(q, jacobians=False)
    truth = np.array([rb.placement(n).translation for n in names])
    p_r = rb.placement(ex.right_sole).translation
    R_imu = rb.placement("imu_mounted").rotation
    quat = pin.Quaternion(R_imu)
    fb = FloatingBaseEstimator(rb, "imu_mounted", ex.left_sole, ex.right_sole, points=names)
    base, soles, pts = fb.update(q[7:], [quat.w, quat.x, quat.y, quat.z], "right", p_r)
    assert np.max(np.abs(pts - truth)) < 1e-9
    assert np.max(np.abs(base.q[:3] - q[:3])) < 1e-9
    assert np.allclose(soles["left"], world_placement(rb, q, ex.left_sole), atol=1e-9)
    assert np.allclose(base.to_world(np.zeros(3)), q[:3], atol=1e-9)


def world_placement(rb, q, frame):
    rb.update(q, jacobians=False)
    return rb.placement(frame).homogeneous


def test_compiled_floating_base_equals_pinocchios_python_api(talos):
    # the compiled kinematics (native/base.cpp) against pin.forwardKinematics, pin.updateFramePlacements and
    # pin.centerOfMass with the base at the origin, composed with the IMU's orientation and the support sole
    from walker.estimation import FloatingBaseEstimator

    ex, rb = talos
    names = ("left_fsr_FL", "imu_link", "right_fsr_RR", "torso_2_link", "left_fsr_RR")
    fb = FloatingBaseEstimator(rb, "imu_mounted", ex.left_sole, ex.right_sole, points=names)
    model, data = rb.model, rb.model.createData()
    rng = np.random.default_rng(9)
    for i in range(20):
        q = true_configuration(ex, rb, rng)
        quat = rng.normal(size=4) * rng.uniform(0.5, 2.0)  # normalised by the estimator
        p_sole = rng.normal(scale=0.1, size=3)
        support = ("left", "right")[i % 2]
        base, soles, pts = fb.update(q[7:], quat, support, p_sole)
        q0 = np.concatenate([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], q[7:]])
        pin.forwardKinematics(model, data, q0)
        pin.updateFramePlacements(model, data)
        com_base = pin.centerOfMass(model, data, q0)
        oMf = data.oMf
        R_imu = pin.Quaternion(quat[0], quat[1], quat[2], quat[3]).normalized().matrix()
        R = R_imu @ oMf[rb.frame_id("imu_mounted")].rotation.T
        sole = ex.left_sole if support == "left" else ex.right_sole
        p_base = p_sole - R @ oMf[rb.frame_id(sole)].translation
        M = pin.SE3(R, p_base)
        tol = 1e-12
        assert np.max(np.abs(base.R_world_base - R)) < tol and np.max(np.abs(base.p_world_base - p_base)) < tol
        assert np.max(np.abs(base.com - (p_base + R @ com_base))) < tol
        for side, name in (("left", ex.left_sole), ("right", ex.right_sole)):
            assert np.max(np.abs(soles[side] - (M * oMf[rb.frame_id(name)]).homogeneous)) < tol
        world = np.array([(M * oMf[rb.frame_id(n)]).translation for n in names])
        assert np.max(np.abs(pts - world)) < tol
        assert np.array_equal(base.joints, q[7:])


def test_sole_points_replace_their_frames_and_the_base_refuses_bad_input(talos):
    from walker.estimation import FloatingBaseEstimator

    ex, rb = talos
    names = ("left_fsr_FL", "imu_link", "right_fsr_RR")
    fb = FloatingBaseEstimator(rb, "imu_mounted", ex.left_sole, ex.right_sole, points=names)
    offsets = np.array([[0.1, 0.02, -0.01], [0.0, 0.0, 0.05]])
    fb.set_sole_points("right", np.array([0, 1]), offsets)  # a point need not sit on that sole's body
    q = true_configuration(ex, rb, np.random.default_rng(3))
    quat = [1.0, 0.0, 0.0, 0.0]
    base, soles, pts = fb.update(q[7:], quat, "left", np.zeros(3))
    M = pin.SE3(soles["right"])
    assert np.max(np.abs(pts[:2] - np.array([M.act(o) for o in offsets]))) < 1e-12
    # a list, a float32 array and a strided view are the same quaternion
    for same in (np.array(quat, dtype=np.float32), np.repeat(np.array(quat), 2)[::2], tuple(quat)):
        again = fb.update(q[7:], same, "left", np.zeros(3))
        assert np.array_equal(again[2], pts) and np.array_equal(again[0].com, base.com)
    with pytest.raises(ConfigError, match=r"support = 'middle'; valid choices: 'left', 'right'"):
        fb.update(q[7:], quat, "middle", np.zeros(3))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"quaternion \[nan, 0\.0+, 0\.0+, 0\.0+\] cannot be normalised"):
        fb.update(q[7:], [np.nan, 0.0, 0.0, 0.0], "left", np.zeros(3))
    with pytest.raises(ConfigError, match=r"joints must have shape \(\d+,\), got \(3,\)"):
        fb.update(q[7:10], quat, "left", np.zeros(3))
    with pytest.raises(ConfigError, match=r"p_world_sole must have shape \(3,\), got \(2,\)"):
        fb.update(q[7:], quat, "left", np.zeros(2))
    with pytest.raises(ConfigError, match=r"point rows \[3\] out of range 0\.\.2"):
        fb.set_sole_points("left", np.array([3]), np.zeros((1, 3)))


def test_an_unchanged_anchor_is_kept_and_bad_anchors_still_fail_with_the_field(talos):
    ex, rb = talos
    q = ex.q_stand
    rb.update(q, jacobians=False)
    p_l = rb.placement(ex.left_sole).translation.copy()
    p_r = rb.placement(ex.right_sole).translation.copy()
    est = StateEstimator(rb, EstimatorConfig(frames(ex)), p_l, p_r, initial_support="left")
    rec = record(rb, q, fl=forces_for_cop(800, 0, 0))
    first = est.update(rec, p_world_support=p_l.copy())
    kept = est.anchors["left"]
    again = est.update(dataclasses.replace(rec, t=0.01), p_world_support=p_l.copy())
    assert est.anchors["left"] is kept and np.array_equal(again.com, first.com)
    # -0.0 for 0.0 is a new anchor (the same numbers, another bit pattern), as set_anchor stores it
    est.set_anchor("left", np.array([p_l[0], 0.0, p_l[2]]))
    kept = est.anchors["left"]
    est.update(dataclasses.replace(rec, t=0.02), p_world_support=np.array([p_l[0], -0.0, p_l[2]]))
    assert est.anchors["left"] is not kept and np.signbit(est.anchors["left"][1])
    with pytest.raises(ConfigError, match=r"left sole position"):
        est.update(dataclasses.replace(rec, t=0.03), p_world_support=np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ConfigError, match=r"sole position must be \(x, y, z\), got shape \(1, 3\)"):
        est.update(dataclasses.replace(rec, t=0.04), p_world_support=p_l[None, :])
