"""Planner, swing feet, IK and estimator together: along a kinematic walk on talos, the estimate from
synthetic sensors (encoders, IMU, FSRs) equals the IK's configuration, across every support switch."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from walker.estimation import EstimatorConfig, SensorFrames, StateEstimator
from walker.gait import FeetTrajectory, FootstepPlanner, WalkCommand, WalkLimits
from walker.interfaces import FSR_ORDER, SensorRecord
from walker.kinematics import (
    IKConfig,
    IKTarget,
    RobotKinematics,
    WholeBodyIK,
    posture_of,
    sole_placement,
)

from .talos_fsrs import talos_with_fsrs

FSR_XY = {"FL": (0.1, 0.05), "FR": (0.1, -0.05), "RL": (-0.08, 0.05), "RR": (-0.08, -0.05)}


@pytest.fixture(scope="module")
def talos():
    ex, model = talos_with_fsrs(FSR_XY, "{side}_{fsr}")
    return ex, RobotKinematics(model), RobotKinematics(model)  # one for the IK, one for the estimator


def load_share_left(plan, t):
    """The left foot's share of the load: 1/2 standing, moving linearly during each double support onto the
    new support foot (from 1/2 at the start, back to 1/2 at the end)."""
    i = plan.index_at(t)
    if i == 0 or t < plan.t_start:
        return 0.5
    step = plan[i]
    on = 1.0 if step.side == "left" else 0.0
    before = 0.5 if i == 1 else 1.0 - on
    after = 0.5 if i == len(plan) - 1 else on
    s = min(max((t - step.t_begin) / step.double_support, 0.0), 1.0) if step.double_support > 0 else 1.0
    return before + s * (after - before)


def test_estimated_com_and_feet_follow_a_kinematic_walk_through_every_support_switch(talos):
    ex, rb_ik, rb_est = talos
    rb_ik.update(ex.q_stand, jacobians=False)
    pl, pr = rb_ik.placement(ex.left_sole).translation, rb_ik.placement(ex.right_sole).translation
    com0 = rb_ik.com()
    cmd = WalkCommand(
        speed_x=0.1,
        turn_rate=0.15,
        step_duration=0.6,
        step_width=float(pl[1] - pr[1]),
        limits=WalkLimits(min_step_width=0.15, max_step_width=0.3, max_step_forward=0.2),
    )
    plan = (
        FootstepPlanner(standing_time=0.3)
        .plan(cmd, left=(pl[0], pl[1], 0.0), right=(pr[0], pr[1], 0.0), n_steps=4)
        .footsteps
    )
    feet = FeetTrajectory(plan, height=0.04)
    ik = WholeBodyIK(
        rb_ik,
        IKConfig(ex.left_sole, ex.right_sole, ex.torso, posture=posture_of(rb_ik, ex.q_stand, ex.held_joints)),
        ex.q_stand,
    )
    frames = SensorFrames(
        "imu_link",
        ex.left_sole,
        ex.right_sole,
        tuple(f"left_{n}" for n in FSR_ORDER),
        tuple(f"right_{n}" for n in FSR_ORDER),
    )
    # exact synthetic orientation with no gyro: unfiltered (walker.estimation.orientation has its own tests)
    config = EstimatorConfig(frames, support_hysteresis=0.2, orientation_time_constant=0.0)
    est = StateEstimator(rb_est, config, pl, pr, initial_support="left")
    weight = 900.0
    worst_com, worst_sole, switches, seen = 0.0, 0.0, 0, []
    for t in np.arange(0.0, plan.t_final + 0.3, 0.01):
        p = feet.poses(t)
        L, R = (sole_placement(f.x, f.y, f.z, f.yaw) for f in (p["left"], p["right"]))
        com = np.array([*(0.5 * (L.translation[:2] + R.translation[:2])), com0[2] - 0.02])
        res = ik.solve(IKTarget(com=com, left_sole=L, right_sole=R))
        assert res.report.converged
        q = res.q
        # synthetic sensors: IMU attitude of the IK configuration, load split by the gait phase
        rb_ik.update(q, jacobians=False)
        quat = pin.Quaternion(rb_ik.placement("imu_link").rotation)
        share_left = load_share_left(plan, t)
        fl = np.full(4, share_left * weight / 4)
        fr = np.full(4, (1.0 - share_left) * weight / 4)
        rec = SensorRecord(
            t,
            rb_ik.joint_names,
            q[7:].copy(),
            np.zeros(rb_ik.n_joints),
            np.array([quat.w, quat.x, quat.y, quat.z]),
            np.zeros(3),
            np.zeros(3),
            fl,
            fr,
        )
        e = est.update(rec)
        switches += e.support_changed
        seen.append(e.support)
        rb_ik.update(q, jacobians=False)  # the truth (the estimator has its own kinematics object)
        worst_com = max(worst_com, float(np.max(np.abs(e.com - rb_ik.com()))))
        for side, frame in (("left", ex.left_sole), ("right", ex.right_sole)):
            true_sole = rb_ik.placement(frame).translation
            worst_sole = max(worst_sole, float(np.max(np.abs(e.soles[side][:3, 3] - true_sole))))
    # one switch per footstep after the standing feet, and the estimate never drifts from the IK's truth
    assert switches == len(plan) - 2
    print(worst_com, worst_sole)
    assert worst_com < 1e-5 and worst_sole < 1e-5
