"""MuJoCo (MJCF) and Pinocchio (URDF, and MJCF through buildModelFromMJCF) describe the same robot."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from walker.model import JOINT_NAMES, JointMap, frame_id
from walker.model.joint_map import quat_wxyz_to_matrix
from walker.model.nao_like_spec import LINKS, TOTAL_MASS
from walker.sim.mujoco_model import keyframe_data

FRAMES = ("l_sole", "r_sole", "imu", "LFsrFL", "LFsrRR", "RFsrFR", "RFsrRL")


def _random_qpos(model: mujoco.MjModel, rng: np.random.Generator) -> np.ndarray:
    """A random base pose and joint angles uniform within the limits, RHipYawPitch = LHipYawPitch."""
    qpos = np.zeros(model.nq)
    qpos[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    for name in JOINT_NAMES:
        j = model.joint(name)
        qpos[j.qposadr[0]] = rng.uniform(*j.range)
    qpos[model.joint("RHipYawPitch").qposadr[0]] = qpos[model.joint("LHipYawPitch").qposadr[0]]
    return qpos


def _compare(mj_model, data, pin_model, jmap, tol=1e-9):
    mujoco.mj_kinematics(mj_model, data)
    mujoco.mj_comPos(mj_model, data)
    pin_data = pin_model.createData()
    q = jmap.qpos_to_q(data.qpos)
    com = pin.centerOfMass(pin_model, pin_data, q)
    pin.updateFramePlacements(pin_model, pin_data)
    np.testing.assert_allclose(com, data.subtree_com[mj_model.body("torso").id], atol=tol)
    for name in FRAMES:
        placement = pin_data.oMf[frame_id(pin_model, name)]
        np.testing.assert_allclose(placement.translation, data.site(name).xpos, atol=tol, err_msg=name)
        np.testing.assert_allclose(placement.rotation, data.site(name).xmat.reshape(3, 3), atol=tol, err_msg=name)


def test_total_mass_is_nao_v5_and_identical_in_all_models(mj_model, pin_urdf, pin_mjcf):
    mass_spec = sum(link.inertial.mass for link in LINKS)
    mass_mj = float(mj_model.body_subtreemass[mj_model.body("torso").id])
    assert 5.2 <= mass_mj <= 5.5
    assert mass_spec == pytest.approx(TOTAL_MASS, abs=1e-12)
    for pin_model in (pin_urdf, pin_mjcf):
        assert sum(i.mass for i in pin_model.inertias) == pytest.approx(mass_mj, abs=1e-9)


@pytest.mark.parametrize("source", ["urdf", "mjcf"])
def test_com_and_frames_agree_at_stand(mj_model, pin_urdf, pin_mjcf, source):
    pin_model = pin_urdf if source == "urdf" else pin_mjcf
    _compare(mj_model, keyframe_data(mj_model, "stand"), pin_model, JointMap.from_models(mj_model, pin_model))


@pytest.mark.parametrize("source", ["urdf", "mjcf"])
def test_com_and_frames_agree_at_100_random_configurations(mj_model, pin_urdf, pin_mjcf, source):
    pin_model = pin_urdf if source == "urdf" else pin_mjcf
    jmap = JointMap.from_models(mj_model, pin_model)
    rng = np.random.default_rng(3)
    data = mujoco.MjData(mj_model)
    for _ in range(100):
        data.qpos[:] = _random_qpos(mj_model, rng)
        _compare(mj_model, data, pin_model, jmap)


def test_link_inertias_agree(mj_model, pin_urdf, joint_map):
    """Each body's spatial inertia (mass, CoM, rotational inertia about the CoM) is the same in both models."""
    for link in LINKS:
        body = mj_model.body(link.name)
        joint_id = pin_urdf.getJointId("root" if link.joint is None else link.joint.name)
        inertia = pin_urdf.inertias[joint_id]
        assert inertia.mass == pytest.approx(body.mass[0], abs=1e-12)
        np.testing.assert_allclose(inertia.lever, body.ipos, atol=1e-12)
        rot = quat_wxyz_to_matrix(body.iquat)
        np.testing.assert_allclose(inertia.inertia, rot @ np.diag(body.inertia) @ rot.T, atol=1e-12)


def test_velocity_mapping_gives_the_same_frame_and_com_velocities(mj_model, pin_urdf, joint_map):
    """qvel_to_v rotates MuJoCo's world-frame base velocity into Pinocchio's local frame: frame twists agree."""
    rng = np.random.default_rng(5)
    data = mujoco.MjData(mj_model)
    pin_data = pin_urdf.createData()
    for _ in range(20):
        data.qpos[:] = _random_qpos(mj_model, rng)
        data.qvel[:] = rng.normal(size=mj_model.nv)
        mujoco.mj_forward(mj_model, data)
        mujoco.mj_subtreeVel(mj_model, data)
        q = joint_map.qpos_to_q(data.qpos)
        v = joint_map.qvel_to_v(data.qpos, data.qvel)
        np.testing.assert_allclose(joint_map.v_to_qvel(q, v), data.qvel, atol=1e-12)
        pin.forwardKinematics(pin_urdf, pin_data, q, v)
        pin.updateFramePlacements(pin_urdf, pin_data)
        for name in ("l_sole", "imu"):
            twist = pin.getFrameVelocity(pin_urdf, pin_data, frame_id(pin_urdf, name), pin.LOCAL_WORLD_ALIGNED)
            mj_twist = np.zeros(6)  # (angular, linear) in world orientation
            mujoco.mj_objectVelocity(mj_model, data, mujoco.mjtObj.mjOBJ_SITE, mj_model.site(name).id, mj_twist, 0)
            np.testing.assert_allclose(twist.linear, mj_twist[3:], atol=1e-10, err_msg=name)
            np.testing.assert_allclose(twist.angular, mj_twist[:3], atol=1e-10, err_msg=name)
        pin.centerOfMass(pin_urdf, pin_data, q, v)
        np.testing.assert_allclose(pin_data.vcom[0], data.subtree_linvel[mj_model.body("torso").id], atol=1e-10)


def test_configuration_mapping_round_trips_and_reorders_the_quaternion(mj_model, joint_map):
    rng = np.random.default_rng(7)
    qpos = _random_qpos(mj_model, rng)
    q = joint_map.qpos_to_q(qpos)
    np.testing.assert_array_equal(q[3:7], qpos[[4, 5, 6, 3]])  # (x, y, z, w) <- (w, x, y, z)
    np.testing.assert_array_equal(joint_map.q_to_qpos(q), qpos)
    assert joint_map.joint_names == JOINT_NAMES  # MuJoCo's qpos order is the spec's order
    angles = {n: float(qpos[mj_model.joint(n).qposadr[0]]) for n in JOINT_NAMES}
    np.testing.assert_array_equal(joint_map.pin_configuration(angles, qpos[:3], qpos[3:7]), q)
