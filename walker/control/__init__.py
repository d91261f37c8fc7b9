"""The whole-body walker: one control tick from a sensor record to servo targets (no MuJoCo).

sensors -> estimation (CoM, ZMP, contacts) -> observer -> balance strategy (plan changes) -> reference window
-> preview law (or a pattern law) -> body targets + IK -> servo targets.
"""

from walker.control.config import WalkerConfig
from walker.control.robot_setup import RobotSetup
from walker.control.walking_controller import WalkingController

__all__ = ["RobotSetup", "WalkerConfig", "WalkingController"]
