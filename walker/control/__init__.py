"""The whole-body walker: one control tick from a sensor record to servo targets (no MuJoCo).

sensors -> estimation (CoM, ZMP) -> observer -> balance strategy (footsteps) -> reference ZMP -> preview
controller -> swing feet + IK -> servo targets.
"""

from walker.control.config import WalkerConfig
from walker.control.robot_setup import RobotSetup, example_setup, nao_like_setup
from walker.control.walking_controller import WalkingController

__all__ = ["RobotSetup", "WalkerConfig", "WalkingController", "example_setup", "nao_like_setup"]
