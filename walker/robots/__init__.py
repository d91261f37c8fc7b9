"""Robot descriptions: any humanoid for the walker from one ``robot.toml`` (``docs/robots.md``).

* :mod:`walker.robots.description`: the schema (frozen dataclasses) and its strict loader,
  :func:`load_description`;
* :mod:`walker.robots.kinematics`: the Pinocchio model of a description, checked name by name, with the frames
  the description adds, the stand configuration and the robot's measured scales;
* :mod:`walker.robots.derive`: the walker's settings derived from those scales;
* :mod:`walker.robots.setup`: :func:`robot_setup` (a :class:`walker.control.RobotSetup`), :class:`RobotExtras`,
  :func:`load_robot` and :func:`known_robot` (loaded once, for reading);
* :mod:`walker.robots.catalog`: which robot a name or a path means (shipped names, description paths);
* :mod:`walker.robots.paths`: ``package://`` and relative paths.

No MuJoCo here: :mod:`walker.sim.robot_model` builds the simulated robot from the same description.
"""

from walker.robots.catalog import robot_path, shipped_robots
from walker.robots.derive import DerivedSettings, RobotGeometry, derive_limits, derive_settings
from walker.robots.description import DescriptionError, RobotDescription, load_description
from walker.robots.kinematics import PinocchioRobot, build_pinocchio
from walker.robots.setup import Robot, RobotExtras, known_robot, load_robot, robot_extras, robot_setup

__all__ = [
    "DerivedSettings",
    "DescriptionError",
    "PinocchioRobot",
    "Robot",
    "RobotDescription",
    "RobotExtras",
    "RobotGeometry",
    "build_pinocchio",
    "derive_limits",
    "derive_settings",
    "known_robot",
    "load_description",
    "load_robot",
    "robot_extras",
    "robot_path",
    "robot_setup",
    "shipped_robots",
]
