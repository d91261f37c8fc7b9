"""The Pinocchio model of a described robot, checked against its description, and the robot's measured scales.

:func:`build_pinocchio` reads the model file (``model.pinocchio_file`` if given, else ``model.file``): a URDF
through ``pin.buildModelFromUrdf`` with a free-flyer root joint named ``root``, an MJCF through
``pin.buildModelFromMJCF`` (its free joint becomes the free flyer; a model without one gets a free flyer named
``root``). URDF links and MJCF bodies become BODY frames, MJCF sites and URDF fixed links frames of their names.

It then adds the frames the description adds (sole and IMU frames given with a ``body``, and the four touch
sites of a foot whose FSRs the simulator adds), at the placements :func:`added_frames` gives: the same numbers
the MuJoCo builder (:mod:`walker.sim.robot_model`) puts its sites at, so the two models agree frame by frame.

Every name of the description is checked against the model here, and every problem is reported at once
(:class:`~walker.robots.description.DescriptionError`): joints that do not exist or are not 1-DoF, leg joints
that are not on the chain from the root to their foot, frames and bodies that do not exist, servo groups that
match no joint or joints that have no servo, stand angles outside the joint limits, soles that are not flat or
not level with each other at the stand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fnmatch import fnmatchcase
from pathlib import Path

import numpy as np
import pinocchio as pin

from walker.errors import ModelError
from walker.robots.derive import RobotGeometry
from walker.robots.description import SIDES, DescriptionError, Problems, RobotDescription

ROOT_JOINT = "root"
SOLE_TILT_TOLERANCE = 0.01  # [rad] how far a sole may be tilted at the stand
SOLE_LEVEL_TOLERANCE = 0.005  # [m] how far the two soles may differ in height at the stand
LIMIT_TOLERANCE = 1e-9  # [rad] a stand angle this far beyond a joint limit still counts as inside


@dataclass(frozen=True)
class AddedFrame:
    """A frame the description adds: on ``parent`` (an existing frame: a body, or a sole frame of the file),
    at ``pos`` / rotation ``rot`` (3, 3) in the parent's frame."""

    name: str
    parent: str
    pos: tuple[float, float, float]
    rot: tuple[tuple[float, float, float], ...]

    def se3(self) -> pin.SE3:
        return pin.SE3(np.array(self.rot, dtype=float), np.array(self.pos, dtype=float))


def rpy_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (URDF's convention)."""
    return np.asarray(pin.rpy.rpyToMatrix(*map(float, rpy)))


def _added(name: str, parent: str, pos, rot) -> AddedFrame:
    r = np.asarray(rot, dtype=float)
    return AddedFrame(
        name,
        parent,
        (float(pos[0]), float(pos[1]), float(pos[2])),
        tuple((float(a), float(b), float(c)) for a, b, c in r),
    )


def fsr_site_layout(
    desc: RobotDescription, side: str
) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """Where the simulator adds the four FSR-like touch sites of foot ``side`` (FL, FR, RL, RR), in the sole
    frame: a box over each quadrant of the sole rectangle, from its centre to 3 mm past its corner and 5 mm above
    and below the sole plane, so that each corner contact of the sole box falls in exactly one site. Returns
    (centre, half sizes) per site."""
    margin = 0.003  # [m]
    x_min, x_max, y_min, y_max = desc.feet.rectangle(side)
    cx, cy = 0.5 * (x_min + x_max), 0.5 * (y_min + y_max)
    out = []
    for corner_x, corner_y in ((x_max, y_max), (x_max, y_min), (x_min, y_max), (x_min, y_min)):
        far_x = corner_x + math.copysign(margin, corner_x - cx)
        far_y = corner_y + math.copysign(margin, corner_y - cy)
        centre = (0.5 * (cx + far_x), 0.5 * (cy + far_y), 0.0)
        out.append((centre, (0.5 * abs(far_x - cx), 0.5 * abs(far_y - cy), 0.005)))
    return out


def added_frames(desc: RobotDescription, existing: set[str]) -> list[AddedFrame]:
    """The frames the description adds to a model whose frames are ``existing`` (names), in the order they
    are added: the sole frames, the IMU frame, then each foot's touch sites the model lacks (on the sole frame)."""
    frames: list[AddedFrame] = []
    for side in SIDES:
        sole = desc.foot(side).sole
        if sole.added:
            frames.append(_added(sole.name, sole.body, sole.pos, rpy_matrix(sole.rpy)))
    imu = desc.sensors.imu.frame
    if imu.added:
        frames.append(_added(imu.name, imu.body, imu.pos, rpy_matrix(imu.rpy)))
    feet = desc.sensors.feet
    if feet.kind == "touch":
        for side in SIDES:
            names = getattr(feet, side)
            if all(n in existing for n in names):
                continue
            for name, (centre, _) in zip(names, fsr_site_layout(desc, side), strict=True):
                if name not in existing:
                    frames.append(_added(name, desc.foot(side).sole.name, centre, np.eye(3)))
    return frames


def _file_kind(path: Path) -> str:
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{path}: malformed XML: {exc}") from None
    if root.tag == "robot":
        return "urdf"
    if root.tag == "mujoco":
        return "mjcf"
    raise ModelError(f"{path}: root element <{root.tag}> is neither <robot> (URDF) nor <mujoco> (MJCF)")


def read_pinocchio(path: Path) -> pin.Model:
    """The Pinocchio model of an MJCF or URDF file with a free-flyer root (module docstring)."""
    if not path.is_file():
        raise ModelError(f"{path}: model file not found")
    kind = _file_kind(path)
    try:
        if kind == "urdf":
            model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer(), ROOT_JOINT)
        else:
            model = pin.buildModelFromMJCF(str(path))
            if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
                model = pin.buildModelFromMJCF(str(path), pin.JointModelFreeFlyer(), ROOT_JOINT)
                if isinstance(model, tuple):
                    model = model[0]
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{path}: Pinocchio could not build the model: {exc}") from None
    return model


def _frame_names(model: pin.Model) -> set[str]:
    return {f.name for f in model.frames}


def _body_names(model: pin.Model) -> list[str]:
    return [f.name for f in model.frames if f.type == pin.FrameType.BODY]


def _listing(names, limit: int = 40) -> str:
    names = sorted(names)
    shown = ", ".join(names[:limit])
    return shown + (f", ... ({len(names) - limit} more)" if len(names) > limit else "")


def _joint_chain(model: pin.Model, joint_id: int) -> set[int]:
    chain = set()
    j = joint_id
    while j > 0:
        chain.add(j)
        j = int(model.parents[j])
    return chain


@dataclass(frozen=True)
class PinocchioRobot:
    """A described robot's Pinocchio model (added frames included), its stand and its measured scales."""

    model: pin.Model
    added: tuple[AddedFrame, ...]
    q_stand: np.ndarray  # standing configuration, the lower sole on z = 0
    geometry: RobotGeometry
    root_body: str
    torso_frame: str


def check_names(desc: RobotDescription, model: pin.Model, problems: Problems) -> None:
    """Every joint, body and frame name of the description against the Pinocchio model."""
    joints = list(model.names)[1:]
    joint_ids = {n: i for i, n in enumerate(model.names)}
    frames = _frame_names(model)
    bodies = set(_body_names(model))
    places = {f.name for f in model.frames if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)}
    one_dof = {n for n in joints if model.joints[joint_ids[n]].nq == 1 and model.joints[joint_ids[n]].nv == 1}

    def joint(where: str, name: str) -> int | None:
        if name not in joint_ids:
            problems.add(where, f"no joint {name!r} in the model; joints: {_listing(one_dof)}")
            return None
        if name not in one_dof:
            problems.add(where, f"joint {name!r} is not a 1-DoF joint ({model.joints[joint_ids[name]].shortname()})")
            return None
        return joint_ids[name]

    for side in SIDES:
        foot = desc.foot(side)
        foot_joint = None
        if foot.body not in bodies:
            problems.add(f"feet.{side}.body", f"no body {foot.body!r} in the model; bodies: {_listing(bodies)}")
        else:
            foot_joint = int(model.frames[model.getFrameId(foot.body, pin.FrameType.BODY)].parentJoint)
        chain = _joint_chain(model, foot_joint) if foot_joint is not None else None
        leg = desc.leg(side)
        for role in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"):
            name = getattr(leg, role)
            jid = joint(f"legs.{side}.{role}", name)
            if jid is not None and chain is not None and jid not in chain:
                problems.add(
                    f"legs.{side}.{role}",
                    f"joint {name!r} does not move feet.{side}.body {foot.body!r} (it is not on the chain from the "
                    "root to that foot: wrong side or wrong joint?)",
                )
        sole = foot.sole
        if sole.added:
            if sole.body not in bodies:
                problems.add(
                    f"feet.{side}.sole.body", f"no body {sole.body!r} in the model; bodies: {_listing(bodies)}"
                )
        elif sole.name not in frames:
            problems.add(
                f"feet.{side}.sole",
                f"no frame {sole.name!r} in the model (give it as a table {{name, body, pos}} to add it); "
                f"links, bodies and sites: {_listing(places)}",
            )
    for i, (a, b) in enumerate(desc.legs.coupled):
        joint(f"legs.coupled[{i}][0]", a)
        joint(f"legs.coupled[{i}][1]", b)
    imu = desc.sensors.imu.frame
    if imu.added:
        if imu.body not in bodies:
            problems.add("sensors.imu.frame.body", f"no body {imu.body!r} in the model; bodies: {_listing(bodies)}")
    elif imu.name not in frames:
        problems.add(
            "sensors.imu.frame",
            f"no frame {imu.name!r} in the model (give it as a table {{name, body, pos}} to add it); "
            f"links, bodies and sites: {_listing(places)}",
        )
    if desc.model.root and desc.model.root not in bodies:
        problems.add("model.root", f"no body {desc.model.root!r} in the model; bodies: {_listing(bodies)}")
    if desc.model.torso and desc.model.torso not in frames:
        problems.add("model.torso", f"no frame {desc.model.torso!r} in the model")
    # servos: every joint but a coupled follower has exactly one group; every group matches a joint
    followers = set(desc.legs.followers())
    servos = desc.actuators.servo
    matched = [0] * len(servos)
    for name in sorted(one_dof, key=lambda n: joint_ids[n]):
        groups = desc.actuators.servo_of(name)
        for g in groups:
            matched[g] += 1
        if name in followers:
            named = [g for g in groups if name in servos[g].joints]
            if named:
                problems.add(
                    f"actuators.servo[{named[0]}].joints",
                    f"joint {name!r} follows its coupled driver and has no servo of its own",
                )
            continue
        if not groups:
            problems.add("actuators.servo", f"joint {name!r} has no servo (no group's joints match it)")
        elif len(groups) == 1 and servos[groups[0]].needs_model_force():
            effort = model_effort(model, name)
            if not (math.isfinite(effort) and effort > 0.0):
                problems.add(
                    f"actuators.servo[{groups[0]}].force",
                    f"joint {name!r} has no torque limit in the model file: give the group's force",
                )
        elif len(groups) > 1:
            problems.add("actuators.servo", f"joint {name!r} is matched by groups {groups} (one group per joint)")
    for g, count in enumerate(matched):
        if count == 0:
            problems.add(
                f"actuators.servo[{g}].joints",
                f"{list(servos[g].joints)} match(es) no joint of the model; joints: {_listing(one_dof)}",
            )
    for name in desc.stand.joints:
        if name not in one_dof:
            problems.add(f"stand.joints.{name}", f"no 1-DoF joint {name!r} in the model; joints: {_listing(one_dof)}")


def model_effort(model: pin.Model, joint: str) -> float:
    """[N m] the torque limit the model file gives joint ``joint`` (a URDF's effort; inf when none)."""
    return float(model.effortLimit[model.joints[model.getJointId(joint)].idx_v])


def lock_joints(desc: RobotDescription, model: pin.Model, problems: Problems) -> pin.Model:
    """``model`` without the joints ``model.locked`` names, fixed at angle 0 (``pin.buildReducedModel``: their
    bodies' inertias merge into the parent joint's, their frames stay)."""
    if not desc.model.locked:
        return model
    ids = [j for j in range(2, model.njoints) if desc.is_locked(model.names[j])]
    for pattern in desc.model.locked:
        if not any(fnmatchcase(model.names[j], pattern) for j in ids):
            problems.add("model.locked", f"{pattern!r} matches no joint of the model")
    return pin.buildReducedModel(model, ids, pin.neutral(model)) if ids else model


def check_masses(model: pin.Model, problems: Problems) -> None:
    """Every joint must move some mass and inertia (MuJoCo refuses a moving body without)."""
    for j in range(2, model.njoints):
        inertia = model.inertias[j]
        if not (inertia.mass > 1e-12 and float(np.trace(inertia.inertia)) > 1e-12):
            problems.add(
                "model.locked",
                f"joint {model.names[j]!r} moves no mass or no inertia (MuJoCo cannot simulate it): lock it "
                "(model.locked) or give its link an <inertial>",
            )


def build_pinocchio(desc: RobotDescription) -> PinocchioRobot:
    """The checked Pinocchio model of ``desc`` with its added frames (module docstring); raises
    :class:`DescriptionError` listing every problem, :class:`ModelError` for an unreadable file."""
    problems = Problems()
    model = lock_joints(desc, read_pinocchio(desc.pinocchio_path), problems)
    check_masses(model, problems)
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        problems.add("model.file", "the Pinocchio model has no free-flyer root joint")
        problems.raise_if_any(desc.source)
    check_names(desc, model, problems)

    existing = _frame_names(model)
    added = added_frames(desc, existing)
    for frame in added:
        if frame.name in existing:
            problems.add("", f"frame {frame.name!r} is added by the description but the model already has it")
            continue
        if frame.parent not in existing:
            continue  # a missing body or sole: a problem already
        parent = model.frames[model.getFrameId(frame.parent)]
        placement = parent.placement * frame.se3()
        model.addFrame(
            pin.Frame(frame.name, parent.parentJoint, model.getFrameId(frame.parent), placement, pin.FrameType.OP_FRAME)
        )
        existing.add(frame.name)
    soles = all(desc.foot(side).sole.name in existing for side in SIDES)
    if not soles:
        problems.raise_if_any(desc.source)
    root_body = desc.model.root or _root_body(model)
    torso = desc.model.torso or root_body
    q = stand_configuration(desc, model, problems)  # also with other problems: its own are named too
    problems.raise_if_any(desc.source)
    geometry = measure(desc, model, q, root_body, torso)
    return PinocchioRobot(model, tuple(added), q, geometry, root_body, torso)


def _root_body(model: pin.Model) -> str:
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint == 1:
            return f.name
    raise ModelError("the Pinocchio model has no body on its free-flyer joint")


def stand_configuration(desc: RobotDescription, model: pin.Model, problems: Problems) -> np.ndarray:
    """The stand: the description's joint angles (others 0), base upright, then lowered so that the lower sole
    frame is at z = 0. Angles outside the joint limits, tilted soles and soles at different heights are
    problems."""
    data = model.createData()
    q = pin.neutral(model)
    names = list(model.names)
    for name, angle in desc.stand.joints.items():
        if name not in names:
            continue  # an unknown joint: check_names names it
        j = model.joints[names.index(name)]
        lo, hi = model.lowerPositionLimit[j.idx_q], model.upperPositionLimit[j.idx_q]
        if not lo - LIMIT_TOLERANCE <= angle <= hi + LIMIT_TOLERANCE:
            problems.add(f"stand.joints.{name}", f"{angle!r} rad is outside the joint's limits [{lo:g}, {hi:g}] rad")
        q[j.idx_q] = angle
    pin.framesForwardKinematics(model, data, q)
    soles = {side: data.oMf[model.getFrameId(desc.foot(side).sole.name)] for side in SIDES}
    for side, placement in soles.items():
        tilt = math.acos(max(-1.0, min(1.0, float(placement.rotation[2, 2]))))
        if tilt > SOLE_TILT_TOLERANCE:
            problems.add(
                "stand.joints",
                f"the {side} sole frame {desc.foot(side).sole.name!r} is tilted by {tilt:.4f} rad at the stand "
                f"(at most {SOLE_TILT_TOLERANCE} rad): the soles must be flat on the floor",
            )
    z = {side: float(p.translation[2]) for side, p in soles.items()}
    if abs(z["left"] - z["right"]) > SOLE_LEVEL_TOLERANCE:
        problems.add(
            "stand.joints",
            f"the soles are {1000 * abs(z['left'] - z['right']):.1f} mm apart in height at the stand (at most "
            f"{1000 * SOLE_LEVEL_TOLERANCE:g} mm): both must stand on the floor",
        )
    q[2] -= min(z["left"], z["right"])
    return q


def ik_free_directions(desc: RobotDescription, model: pin.Model, q_stand: np.ndarray, torso: str) -> int:
    """How many directions of the walker's IK variables (the base and the leg joints, a coupled pair counting
    once; held joints fixed) its tasks leave free at the stand: the variables less the rank of the stacked
    Jacobian of the CoM (3 rows), both soles (6 each) and the torso's tilt (2: the walker keeps it upright with
    its yaw free). A robot whose legs have six independent joints each can turn its pelvis about the vertical
    with both soles and the CoM held: one free direction. The Nao's coupled hip yaws close it."""
    data = model.createData()
    pin.computeJointJacobians(model, data, q_stand)
    pin.framesForwardKinematics(model, data, q_stand)
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rows = [pin.jacobianCenterOfMass(model, data, q_stand)]
    for side in SIDES:
        rows.append(pin.getFrameJacobian(model, data, model.getFrameId(desc.foot(side).sole.name), world))
    rows.append(pin.getFrameJacobian(model, data, model.getFrameId(torso), world)[3:5])
    J = np.vstack(rows)
    followers = {b: a for a, b in desc.legs.coupled}

    def column(name: str) -> np.ndarray:
        return J[:, model.joints[model.getJointId(name)].idx_v]

    legs = [
        column(name) + sum((column(f) for f, driver in followers.items() if driver == name), np.zeros(len(J)))
        for name in desc.legs.joints()
        if name not in followers
    ]
    reduced = np.column_stack([J[:, :6], *legs])  # the free flyer's six velocities, then the leg joints
    return int(reduced.shape[1] - np.linalg.matrix_rank(reduced, tol=1e-9))


def measure(
    desc: RobotDescription, model: pin.Model, q_stand: np.ndarray, root_body: str, torso: str | None = None
) -> RobotGeometry:
    """The robot's scales (:class:`RobotGeometry`) from its model at the stand and with straight legs, and the
    directions its IK leaves free (:func:`ik_free_directions`)."""
    data = model.createData()
    com = pin.centerOfMass(model, data, q_stand)
    pin.framesForwardKinematics(model, data, q_stand)
    soles = {side: data.oMf[model.getFrameId(desc.foot(side).sole.name)].translation.copy() for side in SIDES}
    root = data.oMf[model.getFrameId(root_body, pin.FrameType.BODY)].translation.copy()
    sole_z = min(s[2] for s in soles.values())
    q0 = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q0)
    legs = []
    leg_mass = []
    for side in SIDES:
        hip = data.oMi[model.getJointId(desc.leg(side).hip_pitch)].translation.copy()
        sole = data.oMf[model.getFrameId(desc.foot(side).sole.name)].translation.copy()
        legs.append(float(np.linalg.norm(hip - sole)))
        leg_ids = [model.getJointId(n) for n in desc.leg(side).joints()]
        top = min(leg_ids, key=lambda j: len(_joint_chain(model, j)))
        leg_mass.append(float(sum(model.inertias[j].mass for j in model.subtrees[top])))
    return RobotGeometry(
        mass=float(sum(inertia.mass for inertia in model.inertias)),
        com_height=float(com[2] - sole_z),
        leg_length=float(np.mean(legs)),
        root_height=float(root[2] - sole_z),
        stance_width=float(abs(soles["left"][1] - soles["right"][1])),
        sole_length=desc.feet.length,
        sole_width=desc.feet.width,
        leg_mass=float(np.mean(leg_mass)),
        ik_free_directions=ik_free_directions(desc, model, q_stand, torso or root_body),
    )


__all__ = [
    "AddedFrame",
    "DescriptionError",
    "PinocchioRobot",
    "added_frames",
    "build_pinocchio",
    "check_names",
    "fsr_site_layout",
    "ik_free_directions",
    "measure",
    "read_pinocchio",
    "rpy_matrix",
    "stand_configuration",
]
