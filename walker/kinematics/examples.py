"""Humanoids shipped by example-robot-data (URDF kinematics only), for robot-agnostic kinematics checks.

example-robot-data installs only files (no Python loader), under the ``cmeel.prefix`` share folder of the
environment. :func:`example_robot` loads one of the humanoids below with a free-flyer root and returns it with
a standing configuration and the frame names an :class:`~walker.kinematics.ik.IKConfig` needs.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from walker.errors import ConfigError, ModelError
from walker.kinematics.robot import RobotKinematics


@dataclass(frozen=True)
class _Spec:
    urdf: str  # path below the example-robot-data robots folder
    left_sole: str
    right_sole: str
    torso: str
    held_prefixes: tuple[str, ...]  # joints whose name starts with one of these are held
    stand: dict[str, float]  # [rad] standing joint angles (others zero)


@dataclass(frozen=True)
class ExampleRobot:
    kinematics: RobotKinematics
    q_stand: np.ndarray  # standing configuration, soles on z = 0
    left_sole: str
    right_sole: str
    torso: str
    held_joints: tuple[str, ...]  # arms, head, trunk: what a walking IK holds in posture


_SPECS = {
    # talos "half_sitting" (talos.srdf); joints not listed are zero
    "talos": _Spec(
        urdf="talos_data/robots/talos_reduced.urdf",
        left_sole="left_sole_link",
        right_sole="right_sole_link",
        torso="base_link",
        held_prefixes=("arm_", "gripper_", "head_", "torso_"),
        stand={
            "arm_left_1_joint": 0.25847,
            "arm_left_2_joint": 0.173046,
            "arm_left_3_joint": -0.0002,
            "arm_left_4_joint": -0.525366,
            "arm_left_7_joint": 0.1,
            "arm_right_1_joint": -0.25847,
            "arm_right_2_joint": -0.173046,
            "arm_right_3_joint": 0.0002,
            "arm_right_4_joint": -0.525366,
            "arm_right_7_joint": 0.1,
            "leg_left_3_joint": -0.411354,
            "leg_left_4_joint": 0.859395,
            "leg_left_5_joint": -0.448041,
            "leg_left_6_joint": -0.001708,
            "leg_right_3_joint": -0.411354,
            "leg_right_4_joint": 0.859395,
            "leg_right_5_joint": -0.448041,
            "leg_right_6_joint": -0.001708,
            "torso_2_joint": 0.006761,
        },
    ),
    # romeo (Aldebaran naming, like the Nao); knees bent by hand
    "romeo": _Spec(
        urdf="romeo_description/urdf/romeo.urdf",
        left_sole="l_sole",
        right_sole="r_sole",
        torso="torso",
        held_prefixes=(
            "LShoulder",
            "RShoulder",
            "LElbow",
            "RElbow",
            "LWrist",
            "RWrist",
            "LHand",
            "RHand",
            "LFinger",
            "RFinger",
            "LThumb",
            "RThumb",
            "Neck",
            "Head",
            "Trunk",
        ),
        stand={
            "LHipPitch": -0.3,
            "LKneePitch": 0.6,
            "LAnklePitch": -0.3,
            "RHipPitch": -0.3,
            "RKneePitch": 0.6,
            "RAnklePitch": -0.3,
            "LShoulderPitch": 1.5,
            "RShoulderPitch": 1.5,
        },
    ),
}

EXAMPLE_ROBOTS = tuple(_SPECS)


def example_robots_dir() -> Path:
    for base in map(Path, sys.path):
        d = base / "cmeel.prefix/share/example-robot-data/robots"
        if d.is_dir():
            return d
    raise ModelError("example-robot-data is not installed (no cmeel.prefix/share/example-robot-data on sys.path)")


def example_robot(name: str) -> ExampleRobot:
    """Load an example-robot-data humanoid, standing with both soles on z = 0."""
    if name not in _SPECS:
        raise ConfigError(f"unknown example robot {name!r}; valid choices: {', '.join(EXAMPLE_ROBOTS)}")
    spec = _SPECS[name]
    robot = RobotKinematics.from_urdf(example_robots_dir() / spec.urdf)
    stand = {j: v for j, v in spec.stand.items() if j in robot.joint_names}
    q = robot.configuration(stand)
    robot.update(q, jacobians=False)
    q[2] -= 0.5 * (robot.placement(spec.left_sole).translation[2] + robot.placement(spec.right_sole).translation[2])
    held = tuple(j for j in robot.joint_names if j.startswith(spec.held_prefixes))
    return ExampleRobot(robot, q, spec.left_sole, spec.right_sole, spec.torso, held)
