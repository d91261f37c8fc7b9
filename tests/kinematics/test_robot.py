"""The Pinocchio wrapper: names, errors, CoM and frame Jacobians against finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from walker.errors import ConfigError, ModelError
from walker.kinematics import RobotKinematics, example_robot, sole_placement
from walker.kinematics.examples import example_robots_dir

TALOS_URDF = example_robots_dir() / "talos_data/robots/talos_reduced.urdf"


@pytest.fixture(scope="module")
def talos_example():
    return example_robot("talos")


@pytest.fixture(scope="module")
def talos(talos_example):
    return talos_example.kinematics


@pytest.fixture(scope="module")
def talos_q0(talos_example):
    return talos_example.q_stand


def _random_q(robot, q0, rng, scale=0.3):
    v = np.concatenate([rng.normal(scale=0.1, size=6), rng.normal(scale=scale, size=robot.n_joints)])
    return pin.integrate(robot.model, q0, v)


def test_names_and_errors_list_what_is_valid(talos):
    assert talos.n_joints == 32 and talos.joint_names[0] == "leg_left_1_joint"
    assert talos.joint_index("leg_right_4_joint") == 9
    with pytest.raises(ConfigError, match=r"unknown frame 'left_sole'; valid frames: universe, root_joint, "):
        talos.frame_id("left_sole")
    with pytest.raises(ConfigError, match=r"unknown frame .*left_sole_link"):
        talos.frame_id("nope")
    with pytest.raises(ConfigError, match=r"unknown joint 'knee'; valid joints: leg_left_1_joint, "):
        talos.joint_index("knee")
    with pytest.raises(ModelError, match="needs a free-flyer root joint"):
        RobotKinematics(pin.buildModelFromUrdf(str(TALOS_URDF)))
    with pytest.raises(ModelError, match="URDF file not found"):
        RobotKinematics.from_urdf("/nonexistent/robot.urdf")
    with pytest.raises(ConfigError, match=r"configuration has shape \(3,\); expected \(39,\)"):
        talos.update(np.zeros(3))
    with pytest.raises(ConfigError, match=r"expected \(32,\) in the order"):
        talos.configuration(np.zeros(5))


def test_configuration_places_base_and_joints(talos):
    R = pin.utils.rpyToMatrix(0.1, -0.2, 0.3)
    q = talos.configuration({"leg_left_4_joint": 0.5}, p_world_base=(1, 2, 3), R_world_base=R)
    talos.update(q, jacobians=False)
    base = talos.placement("base_link")
    assert np.allclose(base.translation, [1, 2, 3]) and np.allclose(base.rotation, R)
    assert q[7 + talos.joint_index("leg_left_4_joint")] == 0.5
    # the CoM of the whole robot is the mass-weighted mean of the link CoMs
    d = talos.data
    com = (
        sum(
            talos.model.inertias[j].mass * d.oMi[j].act(talos.model.inertias[j].lever)
            for j in range(talos.model.njoints)
        )
        / talos.mass
    )
    assert np.allclose(talos.com(), com, atol=1e-12)


def test_com_and_frame_jacobians_match_finite_differences(talos, talos_q0):
    rng = np.random.default_rng(3)
    q = _random_q(talos, talos_q0, rng)
    talos.update(q)
    Jc = talos.com_jacobian()
    frames = ("left_sole_link", "right_sole_link", "base_link", "torso_2_link")
    J = {f: talos.frame_jacobian(f) for f in frames}
    M = {f: talos.placement(f) for f in frames}
    c = talos.com()
    h = 1e-6
    nv = talos.model.nv
    Jc_fd = np.zeros((3, nv))
    J_fd = {f: np.zeros((6, nv)) for f in frames}
    for i in range(nv):
        dv = np.zeros(nv)
        dv[i] = h
        qp, qm = pin.integrate(talos.model, q, dv), pin.integrate(talos.model, q, -dv)
        Jc_fd[:, i] = (talos.com_at(qp) - talos.com_at(qm)) / (2 * h)
        for f in frames:
            Mp, Mm = talos.placement_at(qp, f), talos.placement_at(qm, f)
            J_fd[f][:3, i] = (Mp.translation - Mm.translation) / (2 * h)
            # world-frame angular velocity: R(q + dv) = exp(w h) R(q)
            J_fd[f][3:, i] = (pin.log3(Mp.rotation @ M[f].rotation.T) - pin.log3(Mm.rotation @ M[f].rotation.T)) / (
                2 * h
            )
    assert np.max(np.abs(Jc - Jc_fd)) < 1e-6
    for f in frames:
        assert np.max(np.abs(J[f] - J_fd[f])) < 1e-6, f
    assert np.allclose(talos.com_at(q), c)


def test_queries_need_an_update_and_sole_placement_is_flat():
    robot = RobotKinematics.from_urdf(TALOS_URDF)
    with pytest.raises(ConfigError, match=r"call RobotKinematics.update\(q\) first"):
        robot.com()
    robot.update(robot.configuration(), jacobians=False)
    with pytest.raises(ConfigError, match="with jacobians=True"):
        robot.com_jacobian()
    M = sole_placement(0.1, -0.2, 0.0, 0.5)
    assert np.allclose(M.rotation @ [0, 0, 1], [0, 0, 1]) and np.allclose(
        M.rotation @ [1, 0, 0], [np.cos(0.5), np.sin(0.5), 0]
    )
