"""Kinematics: a robot-agnostic Pinocchio wrapper and whole-body IK for walking (no MuJoCo)."""

from walker.kinematics.examples import EXAMPLE_ROBOTS, ExampleRobot, example_robot
from walker.kinematics.ik import IKConfig, IKReport, IKResult, IKTarget, WholeBodyIK, posture_of, upright
from walker.kinematics.robot import RobotKinematics, flat_on_ground, sole_placement

__all__ = [
    "EXAMPLE_ROBOTS",
    "ExampleRobot",
    "IKConfig",
    "IKReport",
    "IKResult",
    "IKTarget",
    "RobotKinematics",
    "WholeBodyIK",
    "example_robot",
    "flat_on_ground",
    "posture_of",
    "sole_placement",
    "upright",
]
