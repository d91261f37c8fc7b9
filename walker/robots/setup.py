"""The walker's robot data from a description: :func:`robot_setup` (a :class:`walker.control.RobotSetup`) and
:class:`RobotExtras`, what a described robot carries that ``RobotSetup`` has no field for (the sole rectangles,
the leg joints by role, the kind of foot force sensing, the derived settings, the default gait and the limits).

``load_robot(path)`` does it all: reads and checks the description, builds the Pinocchio model, the setup and
the extras. No MuJoCo here; :mod:`walker.sim.robot_model` builds the simulated robot from the same description.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from walker.control.robot_setup import RobotSetup
from walker.estimation import SensorFrames
from walker.kinematics import RobotKinematics
from walker.robots.catalog import robot_path, shipped_robots
from walker.robots.derive import DerivedSettings, RobotGeometry, derive_limits, derive_settings
from walker.robots.description import SIDES, DescriptionError, Gait, Leg, Physics, RobotDescription, load_description
from walker.robots.kinematics import PinocchioRobot, build_pinocchio, model_effort

Rectangle = tuple[float, float, float, float]


@dataclass(frozen=True)
class RobotExtras:
    """A described robot's data beyond :class:`~walker.control.RobotSetup`."""

    name: str
    legs: dict[str, Leg]  # "left"/"right" -> the leg's joints by role
    foot_bodies: dict[str, str]  # side -> foot body
    sole_rectangles: dict[str, Rectangle]  # side -> (x_min, x_max, y_min, y_max) [m] in the sole frame
    foot_force: str  # "touch", "force_torque" or "none" (the simulator stands in with contact forces)
    orientation_sensor: bool  # False: the IMU's orientation is estimated from its accelerometer and gyro
    root_body: str
    geometry: RobotGeometry
    settings: DerivedSettings
    limits: dict[str, float]  # walker.gait.WalkLimits fields
    gait: Gait
    physics: Physics

    @property
    def foot_force_fallback(self) -> bool:
        """True when the robot has no foot force sensors and the walk reads contact forces at the soles."""
        return self.foot_force == "none"

    def walk_limits(self) -> Any:
        from walker.gait import WalkLimits

        return WalkLimits(**self.limits)

    def walk_command(self, step_width: float) -> Any:
        """The default gait as a :class:`walker.gait.WalkCommand` (``step_width`` when the gait leaves it 0)."""
        from walker.gait import WalkCommand

        return WalkCommand(
            speed_x=self.gait.speed,
            step_duration=self.gait.step_duration,
            double_support=self.gait.double_support,
            step_width=self.gait.step_width or step_width,
            limits=self.walk_limits(),
        )

    def walker_config(self, **changes: Any) -> Any:
        """A :class:`walker.control.WalkerConfig` with the derived settings (then ``changes``)."""
        from walker.control.config import WalkerConfig

        fields: dict[str, Any] = self.settings.walker_config_fields() | changes
        return dataclasses.replace(WalkerConfig(), **fields)

    def fall_criteria(self) -> dict[str, float]:
        """Fields of :class:`walker.sim.monitors.FallCriteria`."""
        return {"min_torso_height": self.settings.min_torso_height, "max_tilt": self.settings.max_tilt}


@dataclass(frozen=True)
class Robot:
    description: RobotDescription
    pinocchio: PinocchioRobot
    setup: RobotSetup
    extras: RobotExtras


def robot_setup(
    description: RobotDescription, pinocchio: PinocchioRobot | None = None, settings: DerivedSettings | None = None
) -> RobotSetup:
    """The :class:`~walker.control.RobotSetup` of a described robot: its Pinocchio model with the added frames,
    the sensor frames, torso frame, coupled and held joints (every joint not in a leg), the stand (the lower sole
    on z = 0), the servo gains (0 for a coupled follower, which has no motor of its own) and the IK's torso and
    posture weights and warm start of ``settings`` (default: derived from the robot)."""
    robot = pinocchio or build_pinocchio(description)
    if settings is None:
        settings = derive_settings(robot.geometry, description.walker, gravity=description.physics.gravity)
    kin = RobotKinematics(robot.model)
    d = description
    feet = d.sensors.feet
    fsr: dict[str, tuple[str, str, str, str]] = {}
    points: dict[str, Any] = {}
    for side in SIDES:
        sole = d.foot(side).sole.name
        if feet.kind == "touch":
            a, b, c, e = getattr(feet, side)
            fsr[side] = (a, b, c, e)
            points[side] = d.feet.corners(side) if feet.load_points == "corners" else None
        else:  # four virtual FSRs at the sole rectangle's corners (walker.sim.foot_force)
            fsr[side] = (sole, sole, sole, sole)
            points[side] = d.feet.corners(side)
    frames = SensorFrames(
        imu=d.sensors.imu.frame.name,
        left_sole=d.feet.left.sole.name,
        right_sole=d.feet.right.sole.name,
        left_fsr=fsr["left"],
        right_fsr=fsr["right"],
        left_fsr_points=points["left"],
        right_fsr_points=points["right"],
    )
    legs = set(d.legs.joints())
    coupled = {n for pair in d.legs.coupled for n in pair}
    held = tuple(n for n in kin.joint_names if n not in legs and n not in coupled)
    followers = set(d.legs.followers())
    kp = np.zeros(kin.n_joints)
    kv = np.zeros(kin.n_joints)
    for i, name in enumerate(kin.joint_names):
        if name in followers:
            continue
        (group,) = d.actuators.servo_of(name)  # exactly one: checked by build_pinocchio
        kp[i], kv[i], _ = d.actuators.servo[group].gains(model_effort(robot.model, name))
    return RobotSetup(
        kinematics=kin,
        frames=frames,
        torso_frame=robot.torso_frame,
        coupled_joints=tuple((a, b) for a, b in d.legs.coupled),
        held_joints=held,
        q_stand=robot.q_stand.copy(),
        servo_stiffness=kp,
        servo_damping=kv,
        weight_torso=settings.weight_torso,
        weight_posture=settings.weight_posture,
        ik_extrapolate=settings.ik_extrapolate == 1.0,
    )


def robot_extras(description: RobotDescription, pinocchio: PinocchioRobot) -> RobotExtras:
    """The extras of a described robot; the derived settings, the limits (derived or given) and the default gait
    must fit together (a problem each otherwise: e.g. a gait faster than the limits allow)."""
    from walker.errors import ConfigError

    d = description
    geometry = pinocchio.geometry
    problems: list[str] = []
    try:
        settings = derive_settings(geometry, d.walker, gravity=d.physics.gravity)
    except ConfigError as exc:
        problems.append(f"walker: {exc}")
    limits = derive_limits(geometry, d.limits)
    extras = None
    if not problems:
        extras = RobotExtras(
            name=d.name,
            legs={side: d.leg(side) for side in SIDES},
            foot_bodies={side: d.foot(side).body for side in SIDES},
            sole_rectangles={side: d.feet.rectangle(side) for side in SIDES},
            foot_force=d.sensors.feet.kind,
            orientation_sensor=d.sensors.imu.orientation,
            root_body=pinocchio.root_body,
            geometry=geometry,
            settings=settings,
            limits=limits,
            gait=d.gait,
            physics=d.physics,
        )
        try:
            extras.walk_limits()
        except ConfigError as exc:
            problems.append(f"limits: {exc}")
        else:
            try:
                extras.walk_command(step_width=geometry.stance_width)
            except ConfigError as exc:
                problems.append(f"gait: {exc} (the limits, derived or given in [limits])")
    if problems or extras is None:
        raise DescriptionError(d.source, problems)
    return extras


def load_robot(robot: str | Path | RobotDescription) -> Robot:
    """Read, check and build a described robot (controller side: no MuJoCo): ``robot`` is a description, the
    name of a shipped one, or the path of a ``robot.toml`` or its folder."""
    if isinstance(robot, RobotDescription):
        description = robot
    else:
        description = load_description(shipped_robots().get(str(robot), robot))
    pinocchio = build_pinocchio(description)
    extras = robot_extras(description, pinocchio)
    setup = robot_setup(description, pinocchio, extras.settings)
    return Robot(description, pinocchio, setup, extras)


def known_robot(model: str, where: str = "sim.model") -> Robot:
    """The robot ``model`` names (:func:`walker.robots.catalog.robot_path`), loaded once per process and
    description file (again when the file changes): what scenarios read from it (default gait, derived settings,
    limits, mass) is asked for at every validation. For reading: a run builds its own with :func:`load_robot`,
    whose kinematics the controller then owns."""
    path = robot_path(model, where).resolve()
    return _load_once(str(path), path.stat().st_mtime_ns)


@functools.lru_cache(maxsize=16)
def _load_once(path: str, mtime_ns: int) -> Robot:
    return load_robot(path)
