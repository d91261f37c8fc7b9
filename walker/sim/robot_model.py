"""The simulated robot of a description, built with MuJoCo's own tools.

:func:`build_mujoco` reads the model file with ``mujoco.MjSpec.from_file`` (MJCF, or URDF through MuJoCo's URDF
importer), adds what the file lacks and compiles once, compiler warnings as errors:

* **URDF import settings**, chosen so that MuJoCo's model has Pinocchio's masses and frames
  (``docs/robots.md``, "How MuJoCo and Pinocchio are made to agree"): ``fusestatic`` on (MuJoCo's URDF default:
  a link fixed to its parent is merged into it, as Pinocchio merges its inertia into the parent joint's body;
  the sites the builder puts on such a link move with it), ``inertiafromgeom`` off (the URDF's ``<inertial>``
  only, as Pinocchio; MuJoCo's default "auto" would give a link without one the mass of its geoms),
  ``boundmass``/``boundinertia`` 0 (no clamping), ``balanceinertia`` off, ``discardvisual`` on unless the
  description keeps meshes to look at. ``package://`` mesh paths are resolved (:mod:`walker.robots.paths`);
  the URDF importer's other defaults stay (joint armature 0 unless a servo group sets it; URDF ``effort`` becomes
  the joint's ``actuatorfrcrange``, URDF ``<dynamics damping friction>`` its damping and frictionloss);
* a **free joint** ``root`` on the root body (a URDF's root link is fixed to the world otherwise);
* a **floor** geom ``floor`` (a plane) and a light when the file has none;
* **sole collision** (``feet.collision = "box"``): the foot's collision geoms (its body's and those of links fused
  into it) are replaced by one box per sole, ``feet.length`` x ``feet.width`` x ``feet.thickness``, its bottom
  face on the sole plane, massless (it must not change the foot's inertia). Contact filtering is then the
  walker's: floor contype 1 / conaffinity 1; left sole 4 / 9 and right sole 8 / 5 (the floor and each other);
  every other collision geom 2 / 1 (the floor only, no self-collision). The file's meshes (``collision.meshes``)
  are removed ("off"), kept as visual-only geoms ("visual", contype 0) or kept touching the floor ("floor");
* **sites** for added frames (soles, IMU, FSR-like touch volumes; :func:`walker.robots.kinematics.added_frames`
  gives the numbers Pinocchio uses too) and, for ``force_torque`` feet, a massless body between the foot and its
  sole box carrying the force and torque sensors;
* **sensors** the file lacks: joint position and velocity per hinge, gyro, accelerometer, orientation (when the
  IMU has one), the FSR-like touch sensors, per-foot contact sensors (``data="found force torque pos"``,
  ``reduce="netforce"``: ground truth, and the readings of a robot without foot force sensors);
* **servos** (``actuators.source = "add"``): the file's actuators are removed and each joint but a coupled follower
  gets a position servo with the group's kp, kv and force limit (its ``ctrlrange`` the joint range); a coupled
  follower gets a joint equality to its driver. ``"model"``: the file's servos are kept and checked against the
  description's gains;
* **physics options** (timestep, integrator, noslip iterations, gravity) and the **stand keyframe**: the
  description's angles, the base upright and lowered until the lower sole frame is on z = 0, the servo targets at
  the stand angles (a keyframe named ``stand.keyframe`` in the file is used as it is, after checking its angles).

Every inconsistency between the description and the file is a problem, reported all at once in a
:class:`~walker.robots.description.DescriptionError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from walker.errors import ModelError
from walker.robots.description import SIDES, Frame, Problems, RobotDescription
from walker.robots.kinematics import fsr_site_layout, rpy_matrix
from walker.robots.paths import resolve_path
from walker.sim.mujoco_model import compile_strictly, keyframe_data
from walker.sim.mujoco_sensors import SensorMap

ROOT_JOINT = "root"
FLOOR = "floor"
STAND_KEY = "stand"
_FLOOR_BITS = (1, 1)
_SOLE_BITS = {"left": (4, 1 | 8), "right": (8, 1 | 4)}
_BODY_BITS = (2, 1)
_GEOM = mujoco.mjtGeom
_SENS = mujoco.mjtSensor
_OBJ = mujoco.mjtObj
_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
_REL = 1e-9  # relative tolerance of a gain of the file against the description's


@dataclass(frozen=True)
class MujocoRobot:
    """A compiled described robot: the model (scene included), what to read, and what the builder added."""

    model: mujoco.MjModel
    description: RobotDescription
    sensor_map: SensorMap
    kind: str  # "urdf" or "mjcf"
    added: tuple[str, ...]  # what the builder added to the file, one line each
    keyframe: str = STAND_KEY

    def stand_data(self) -> mujoco.MjData:
        return keyframe_data(self.model, self.keyframe)


def _quat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, dtype=float).ravel())
    return q


def _file_kind(path: Path) -> str:
    import xml.etree.ElementTree as ET

    try:
        tag = ET.parse(path).getroot().tag
    except ET.ParseError as exc:
        raise ModelError(f"{path}: malformed XML: {exc}") from None
    if tag not in ("robot", "mujoco"):
        raise ModelError(f"{path}: root element <{tag}> is neither <robot> (URDF) nor <mujoco> (MJCF)")
    return "urdf" if tag == "robot" else "mjcf"


class _Builder:
    def __init__(self, desc: RobotDescription) -> None:
        self.desc = desc
        self.problems = Problems()
        self.added: list[str] = []
        path = desc.model_path
        if not path.is_file():
            raise ModelError(f"{path}: model file not found (model.file = {desc.model.file!r})")
        self.path = path
        self.kind = _file_kind(path)
        try:
            self.spec = mujoco.MjSpec.from_file(str(path))
        except ValueError as exc:
            raise ModelError(f"{path}: MuJoCo could not read the model: {exc}") from None

    # --- lookups in the spec ----------------------------------------------------------------------------------
    def body(self, name: str):
        return self.spec.body(name)

    def sensor(self, name: str):
        for s in self.spec.sensors:
            if s.name == name:
                return s
        return None

    def site(self, name: str):
        for s in self.spec.sites:
            if s.name == name:
                return s
        return None

    def anchor(self, where: str, frame: Frame):
        """(body, pos, rotation) of a frame of the description in the spec, or None (a problem)."""
        if frame.added:
            body = self.body(frame.body)
            if body is None:
                self.problems.add(f"{where}.body", f"no body {frame.body!r} in the model file")
                return None
            return body, np.array(frame.pos, dtype=float), rpy_matrix(frame.rpy)
        site = self.site(frame.name)
        if site is not None:
            if site.alt.type != mujoco.mjtOrientation.mjORIENTATION_QUAT:
                self.problems.add(where, f"site {frame.name!r} gives its orientation other than as quat")
                return None
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, np.asarray(site.quat, dtype=float))
            return site.parent, np.array(site.pos, dtype=float), R.reshape(3, 3)
        body = self.body(frame.name)
        if body is not None:  # a URDF link (maybe fixed to its parent: fused, with what is put on it)
            return body, np.zeros(3), np.eye(3)
        self.problems.add(where, f"no site or body {frame.name!r} in the model file")
        return None

    def ensure_site(self, where: str, frame: Frame, size=(0.005, 0.005, 0.001)) -> None:
        if self.site(frame.name) is not None:
            return
        a = self.anchor(where, frame)
        if a is None:
            return
        body, pos, R = a
        body.add_site(name=frame.name, pos=pos, quat=_quat(R), size=list(size), group=4)
        self.added.append(f"site {frame.name!r} on body {body.name!r}")

    # --- steps --------------------------------------------------------------------------------------------------
    def compiler(self) -> None:
        if self.kind != "urdf":
            return
        c = self.spec.compiler
        c.fusestatic = True
        c.discardvisual = self.desc.collision.meshes != "visual"
        c.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        c.boundmass = 0.0
        c.boundinertia = 0.0
        c.balanceinertia = False
        c.autolimits = True

    def meshes(self) -> None:
        mode = self.desc.collision.meshes
        mesh_geoms = [g for g in self.spec.geoms if g.type == _GEOM.mjGEOM_MESH]
        if mode == "off":
            for g in mesh_geoms:
                self.spec.delete(g)
            for m in list(self.spec.meshes):
                self.spec.delete(m)
            if mesh_geoms:
                self.added.append(f"removed {len(mesh_geoms)} mesh geoms (collision.meshes = 'off')")
            return
        unreadable = sorted({Path(m.file).suffix for m in self.spec.meshes} - {".stl", ".STL", ".obj", ".OBJ", ".msh"})
        if unreadable:
            self.problems.add(
                "collision.meshes",
                f"the model's meshes include {', '.join(unreadable)} files, which MuJoCo cannot read: use meshes = "
                "'off' (the soles and the file's primitive geoms then carry the contacts)",
            )
            return
        if self.kind == "urdf":
            for m in self.spec.meshes:
                try:
                    p = resolve_path(m.file, self.path.parent, self.desc.model.packages)
                except Exception as exc:
                    self.problems.add("model.file", f"mesh {m.file!r}: {exc}")
                    continue
                if not p.is_file():
                    self.problems.add("model.file", f"mesh {m.file!r} not found (resolved to {p})")
                m.file = str(p)
        if mode == "visual":
            for g in mesh_geoms:
                g.contype, g.conaffinity, g.group = 0, 0, 1

    def lock(self) -> None:
        """Remove the locked joints (and actuators, sensors or equalities on them): their bodies become static
        (a URDF's are then fused into their parents, as Pinocchio merges them)."""
        d = self.desc
        if not d.model.locked:
            return
        locked = [j for j in self.spec.joints if d.is_locked(j.name)]
        names = {j.name for j in locked}
        for a in list(self.spec.actuators):
            if a.target in names:
                self.spec.delete(a)
        for s in list(self.spec.sensors):
            if s.objtype == _OBJ.mjOBJ_JOINT and s.objname in names:
                self.spec.delete(s)
        for e in list(self.spec.equalities):
            if e.type == mujoco.mjtEq.mjEQ_JOINT and (e.name1 in names or e.name2 in names):
                self.spec.delete(e)
        for j in locked:
            self.spec.delete(j)
        if locked:
            shown = ", ".join(sorted(names)[:6]) + (", ..." if len(names) > 6 else "")
            self.added.append(f"{len(locked)} locked joint(s) removed ({shown})")

    def root(self):
        name = self.desc.model.root
        if name:
            body = self.body(name)
            if body is None:
                self.problems.add("model.root", f"no body {name!r} in the model file")
                return None
            return body
        first = self.spec.worldbody.first_body()
        if first is None:
            self.problems.add("model.file", "the model has no body")
        return first

    def free_joint(self, root) -> None:
        kinds = [j.type for j in root.joints]
        if mujoco.mjtJoint.mjJNT_FREE in kinds:
            return
        if kinds:
            self.problems.add("model.root", f"body {root.name!r} has joints but no free joint (a fixed-base model?)")
            return
        if root.parent.name != "world":
            self.problems.add("model.root", f"body {root.name!r} is not a child of the world body")
            return
        root.add_freejoint(name=ROOT_JOINT)
        self.added.append(f"free joint {ROOT_JOINT!r} on {root.name!r}")

    def floor(self) -> None:
        for g in self.spec.worldbody.geoms:
            if g.name == FLOOR:
                if not math.isclose(float(g.friction[0]), self.desc.physics.friction, rel_tol=1e-9):
                    self.problems.add(
                        "physics.friction",
                        f"{self.desc.physics.friction!r} but the model file's floor has {float(g.friction[0])!r}",
                    )
                return
        spec = self.spec
        spec.add_texture(
            name="groundplane",
            type=mujoco.mjtTexture.mjTEXTURE_2D,
            builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
            mark=mujoco.mjtMark.mjMARK_EDGE,
            rgb1=[0.2, 0.3, 0.4],
            rgb2=[0.1, 0.2, 0.3],
            markrgb=[0.8, 0.8, 0.8],
            width=300,
            height=300,
        )
        mat = spec.add_material(name="groundplane", texrepeat=[5, 5], texuniform=True, reflectance=0.1)
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "groundplane"
        f = self.desc.physics.friction
        spec.worldbody.add_geom(
            name=FLOOR,
            type=_GEOM.mjGEOM_PLANE,
            size=[0, 0, 0.05],
            material="groundplane",
            contype=_FLOOR_BITS[0],
            conaffinity=_FLOOR_BITS[1],
            friction=[f, 0.005, 0.0001],
        )
        spec.worldbody.add_light(pos=[0, 0, 3], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
        self.added.append(f"floor geom {FLOOR!r} (friction {f:g}) and a light")

    def _fused_into(self, body) -> list:
        """``body`` and its descendants without joints (links the compiler fuses into it)."""
        out, todo = [], [body]
        while todo:
            b = todo.pop()
            out.append(b)
            todo.extend(c for c in b.bodies if not c.joints)
        return out

    def soles(self) -> None:
        d = self.desc
        if d.feet.collision != "box":
            return
        L, W, T = d.feet.length, d.feet.width, d.feet.thickness
        f = d.physics.friction
        removed = 0
        for side in SIDES:
            foot = self.body(d.foot(side).body)
            if foot is None:
                self.problems.add(f"feet.{side}.body", f"no body {d.foot(side).body!r} in the model file")
                continue
            for b in self._fused_into(foot):
                for g in list(b.geoms):
                    if g.contype or g.conaffinity:
                        self.spec.delete(g)
                        removed += 1
            a = self.anchor(f"feet.{side}.sole", d.foot(side).sole)
            if a is None:
                continue
            body, pos, R = a
            x_min, x_max, y_min, y_max = d.feet.rectangle(side)
            centre = np.array([0.5 * (x_min + x_max), 0.5 * (y_min + y_max), 0.5 * T])
            if d.sensors.feet.kind == "force_torque":
                body, pos, R = self._ft_body(side, body, pos, R), np.zeros(3), np.eye(3)
            body.add_geom(
                name=f"{d.foot(side).sole.name}_box",
                type=_GEOM.mjGEOM_BOX,
                size=[L / 2, W / 2, T / 2],
                pos=pos + R @ centre,
                quat=_quat(R),
                contype=_SOLE_BITS[side][0],
                conaffinity=_SOLE_BITS[side][1],
                friction=[f, 0.005, 0.0001],
                condim=3,
                density=0.0,
                mass=0.0,
                rgba=[0.35, 0.35, 0.38, 1.0],
            )
        self.added.append(
            f"a {L:g} x {W:g} x {T:g} m sole box per foot (replacing {removed} collision geom(s) of the feet)"
        )
        n = 0
        for g in self.spec.geoms:
            if g.name.endswith("_box") and g.name[: -len("_box")] in (d.feet.left.sole.name, d.feet.right.sole.name):
                continue
            if g.name == FLOOR or not (g.contype or g.conaffinity):
                continue
            g.contype, g.conaffinity = _BODY_BITS
            n += 1
        if n:
            self.added.append(f"{n} other collision geom(s) touch the floor only (no self-collision)")

    def _ft_body(self, side: str, body, pos: np.ndarray, R: np.ndarray):
        d = self.desc
        sole = d.foot(side).sole.name
        force, torque = getattr(d.sensors.feet, side)
        ft = body.add_body(name=f"{sole}_ft", pos=pos, quat=_quat(R))
        ft.add_site(name=f"{sole}_ft", size=[0.005, 0.005, 0.001], group=4)
        self.spec.add_sensor(name=force, type=_SENS.mjSENS_FORCE, objtype=_OBJ.mjOBJ_SITE, objname=f"{sole}_ft")
        self.spec.add_sensor(name=torque, type=_SENS.mjSENS_TORQUE, objtype=_OBJ.mjOBJ_SITE, objname=f"{sole}_ft")
        self.added.append(f"force-torque sensor {force!r} / {torque!r} on body {sole + '_ft'!r} under the sole box")
        return ft

    def sites(self) -> None:
        d = self.desc
        for side in SIDES:
            self.ensure_site(f"feet.{side}.sole", d.foot(side).sole)
        self.ensure_site("sensors.imu.frame", d.sensors.imu.frame, size=(0.005, 0.005, 0.005))
        feet = d.sensors.feet
        if feet.kind == "touch":
            for side in SIDES:
                names = getattr(feet, side)
                missing = [n for n in names if self.sensor(n) is None and self.site(n) is None]
                if not missing:
                    continue
                a = self.anchor(f"feet.{side}.sole", d.foot(side).sole)
                if a is None:
                    continue
                body, pos, R = a
                for name, (centre, half) in zip(names, fsr_site_layout(d, side), strict=True):
                    if name in missing:
                        body.add_site(
                            name=name,
                            type=_GEOM.mjGEOM_BOX,
                            pos=pos + R @ np.array(centre),
                            quat=_quat(R),
                            size=list(half),
                            group=4,
                        )
                self.added.append(f"{len(missing)} touch site(s) over the {side} sole's quadrants")

    def sensors(self) -> None:
        d = self.desc
        spec = self.spec
        n_added = 0
        for j in spec.joints:
            if j.type not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
                continue
            for pattern, kind in (
                (d.sensors.joint_position, _SENS.mjSENS_JOINTPOS),
                (d.sensors.joint_velocity, _SENS.mjSENS_JOINTVEL),
            ):
                name = pattern.format(joint=j.name)
                if self.sensor(name) is None:
                    spec.add_sensor(name=name, type=kind, objtype=_OBJ.mjOBJ_JOINT, objname=j.name)
                    n_added += 1
        if n_added:
            self.added.append(f"{n_added} joint position/velocity sensors")
        imu = d.sensors.imu
        wanted = [(imu.gyro, _SENS.mjSENS_GYRO), (imu.accelerometer, _SENS.mjSENS_ACCELEROMETER)]
        if imu.orientation:
            wanted.append((imu.quaternion, _SENS.mjSENS_FRAMEQUAT))
        for name, kind in wanted:
            if self.sensor(name) is None:
                spec.add_sensor(name=name, type=kind, objtype=_OBJ.mjOBJ_SITE, objname=imu.frame.name)
                self.added.append(f"IMU sensor {name!r} on site {imu.frame.name!r}")
        feet = d.sensors.feet
        if feet.kind == "touch":
            for side in SIDES:
                for name in getattr(feet, side):
                    if self.sensor(name) is None:
                        spec.add_sensor(name=name, type=_SENS.mjSENS_TOUCH, objtype=_OBJ.mjOBJ_SITE, objname=name)
        for side, name in zip(SIDES, feet.contact, strict=True):
            if self.sensor(name) is None:
                spec.add_sensor(
                    name=name,
                    type=_SENS.mjSENS_CONTACT,
                    objtype=_OBJ.mjOBJ_XBODY,
                    objname=d.foot(side).body,
                    reftype=_OBJ.mjOBJ_GEOM,
                    refname=FLOOR,
                    intprm=[1 | 2 | 4 | 16, 3, 1],  # data = found force torque pos, reduce = netforce, num = 1
                )
                self.added.append(f"contact sensor {name!r} (foot {d.foot(side).body!r} on the floor)")

    def actuators(self) -> None:
        d = self.desc
        if d.actuators.source != "add":
            return
        spec = self.spec
        for a in list(spec.actuators):
            spec.delete(a)
        followers = dict((b, a) for a, b in d.legs.coupled)
        n = 0
        for j in spec.joints:
            if j.type not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
                continue
            if j.name in followers:
                if not any(e.type == mujoco.mjtEq.mjEQ_JOINT and e.name1 == j.name for e in spec.equalities):
                    spec.add_equality(
                        type=mujoco.mjtEq.mjEQ_JOINT,
                        name1=j.name,
                        name2=followers[j.name],
                        data=[0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0],
                        objtype=_OBJ.mjOBJ_JOINT,
                    )
                    self.added.append(f"joint equality {j.name} = {followers[j.name]}")
                continue
            groups = d.actuators.servo_of(j.name)
            if len(groups) != 1:
                continue  # reported by the Pinocchio checks (no group or several)
            g = d.actuators.servo[groups[0]]
            effort = 0.0
            if j.actfrclimited != mujoco.mjtLimited.mjLIMITED_FALSE and np.any(j.actfrcrange):
                effort = float(max(abs(j.actfrcrange[0]), abs(j.actfrcrange[1])))
            if g.needs_model_force() and effort <= 0.0:
                self.problems.add(
                    f"actuators.servo[{groups[0]}].force",
                    f"joint {j.name!r} has no torque limit in the model file: give the group's force",
                )
                continue
            kp, kv, force = g.gains(effort)
            if g.armature >= 0.0:
                j.armature = g.armature
            if g.damping >= 0.0:
                damping = np.array(j.damping, dtype=float)
                damping[0] = g.damping
                j.damping = damping
            act = spec.add_actuator(name=j.name, target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_position(kp=kp, kv=kv)
            act.forcerange = [-force, force]
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            if j.limited != mujoco.mjtLimited.mjLIMITED_FALSE and j.range[1] > j.range[0]:
                act.ctrlrange = list(j.range)
                act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            n += 1
        self.added.append(f"{n} position servos (actuators.source = 'add')")

    def options(self) -> None:
        p = self.desc.physics
        o = self.spec.option
        o.timestep = p.timestep
        o.integrator = _INTEGRATORS[p.integrator]
        o.noslip_iterations = p.noslip_iterations
        o.gravity = [0.0, 0.0, -p.gravity]

    def keyframe(self) -> tuple[str, bool]:
        """The stand keyframe's name, and whether it is added (filled after compiling)."""
        name = self.desc.stand.keyframe or STAND_KEY
        if any(k.name == name for k in self.spec.keys):
            return name, False
        self.spec.add_key(name=name)
        self.added.append(f"keyframe {name!r} (stand angles, soles on z = 0)")
        return name, True

    def compile(self) -> mujoco.MjModel:
        return compile_strictly(self.path, self.spec.compile)


def _hinges(model: mujoco.MjModel) -> dict[str, int]:
    out = {}
    for j in range(model.njnt):
        if int(model.jnt_type[j]) in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            out[model.joint(j).name] = j
    return out


def _stand(model: mujoco.MjModel, desc: RobotDescription, key: str, built: bool, problems: Problems) -> None:
    """Fill (``built``) or check the stand keyframe ``key`` of the compiled model (module docstring)."""
    k = model.key(key).id
    hinges = _hinges(model)
    data = mujoco.MjData(model)
    if built:
        qpos = model.qpos0.copy()
        for name, angle in desc.stand.joints.items():
            if name in hinges:
                qpos[model.jnt_qposadr[hinges[name]]] = angle
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        z = [float(data.site(desc.foot(side).sole.name).xpos[2]) for side in SIDES]
        root = model.body(desc.model.root).id if desc.model.root else 1
        adr = int(model.jnt_qposadr[model.body_jntadr[root]])
        qpos[adr + 2] -= min(z)
        model.key_qpos[k] = qpos
        ctrl = np.zeros(model.nu)
        for a in range(model.nu):
            if int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT):
                ctrl[a] = qpos[model.jnt_qposadr[model.actuator_trnid[a, 0]]]
        model.key_ctrl[k] = ctrl
        return
    qpos = model.key_qpos[k]
    for name, j in hinges.items():
        want = desc.stand.joints.get(name, 0.0)
        have = float(qpos[model.jnt_qposadr[j]])
        if abs(have - want) > 1e-9:
            problems.add(
                f"stand.joints.{name}", f"{want!r} rad differs from keyframe {key!r} of the model file ({have!r} rad)"
            )


def _check_servos(model: mujoco.MjModel, desc: RobotDescription, problems: Problems) -> None:
    """``actuators.source = "model"``: the file's servos have the description's gains; followers an equality."""
    by_joint: dict[str, int] = {}
    for a in range(model.nu):
        if int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT):
            by_joint[model.joint(int(model.actuator_trnid[a, 0])).name] = a
    followers = {b: a for a, b in desc.legs.coupled}
    for name in _hinges(model):
        if name in followers:
            ok = any(
                int(model.eq_type[e]) == int(mujoco.mjtEq.mjEQ_JOINT)
                and model.joint(int(model.eq_obj1id[e])).name == name
                and model.joint(int(model.eq_obj2id[e])).name == followers[name]
                for e in range(model.neq)
            )
            if not ok:
                problems.add("legs.coupled", f"the model file has no joint equality {name} = {followers[name]}")
            continue
        groups = desc.actuators.servo_of(name)
        if len(groups) != 1:
            continue
        g = desc.actuators.servo[groups[0]]
        where = f"actuators.servo[{groups[0]}]"
        want_kp, want_kv, _ = g.gains(float(model.jnt_actfrcrange[_hinges(model)[name], 1]))
        if name not in by_joint:
            problems.add(where, f"the model file has no actuator on joint {name!r} (actuators.source = 'model')")
            continue
        a = by_joint[name]
        kp, kv = float(model.actuator_gainprm[a, 0]), -float(model.actuator_biasprm[a, 2])
        position = int(model.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE) and math.isclose(
            -float(model.actuator_biasprm[a, 1]), kp, rel_tol=_REL
        )
        if not position:
            problems.add(where, f"actuator {model.actuator(a).name!r} of joint {name!r} is not a position servo")
            continue
        for key, want, have in (("kp", want_kp, kp), ("kv", want_kv, kv)):
            if not math.isclose(want, have, rel_tol=_REL, abs_tol=1e-12):
                problems.add(
                    f"{where}.{key}", f"{want!r} but the model file's servo {model.actuator(a).name!r} has {have!r}"
                )
        if g.force > 0.0:
            have = float(model.actuator_forcerange[a, 1])
            if not model.actuator_forcelimited[a] or not math.isclose(g.force, have, rel_tol=_REL):
                problems.add(
                    f"{where}.force", f"{g.force!r} but the model file's servo {model.actuator(a).name!r} has {have!r}"
                )


def _fsr_points(desc: RobotDescription) -> tuple:
    if desc.sensors.feet.kind == "touch":
        return ((), ())
    return tuple(desc.feet.corners(side) for side in SIDES)


def build_mujoco(desc: RobotDescription) -> MujocoRobot:
    """Compile the simulated robot of ``desc`` (module docstring)."""
    b = _Builder(desc)
    b.compiler()
    b.lock()
    b.meshes()
    root = b.root()
    if root is not None:
        b.free_joint(root)
    b.floor()
    b.soles()
    b.sites()
    b.sensors()
    b.actuators()
    b.options()
    key, built = b.keyframe()
    b.problems.raise_if_any(desc.source)
    model = b.compile()
    problems = Problems()
    _stand(model, desc, key, built, problems)
    if desc.actuators.source == "model":
        _check_servos(model, desc, problems)
    problems.raise_if_any(desc.source)
    root_name = desc.model.root or model.body(1).name
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(key).id)
    mujoco.mj_kinematics(model, data)
    R = data.site(desc.sensors.imu.frame.name).xmat.reshape(3, 3)
    feet = desc.sensors.feet
    sensor_map = SensorMap(
        joint_position=desc.sensors.joint_position,
        joint_velocity=desc.sensors.joint_velocity,
        imu_quat=desc.sensors.imu.quaternion if desc.sensors.imu.orientation else "",
        imu_gyro=desc.sensors.imu.gyro,
        imu_acc=desc.sensors.imu.accelerometer,
        imu_initial_yaw=math.atan2(float(R[1, 0]), float(R[0, 0])),
        foot_force=feet.kind,
        fsr_left=feet.left if feet.kind != "none" else (),
        fsr_right=feet.right if feet.kind != "none" else (),
        contact=feet.contact,
        sole_sites=(desc.feet.left.sole.name, desc.feet.right.sole.name),
        foot_bodies=(desc.feet.left.body, desc.feet.right.body),
        root_body=root_name,
        floor=FLOOR,
        fsr_points=_fsr_points(desc),
    )
    return MujocoRobot(model, desc, sensor_map, b.kind, tuple(b.added), key)


def load_mujoco_robot(path: str | Path | RobotDescription) -> MujocoRobot:
    """:func:`build_mujoco` of the description at ``path`` (a ``robot.toml`` or its folder)."""
    from walker.robots.description import load_description

    desc = path if isinstance(path, RobotDescription) else load_description(path)
    return build_mujoco(desc)


def agreement(mj_model: mujoco.MjModel, pin_model, configurations: int = 5, seed: int = 0, key: str = STAND_KEY):
    """The largest differences between MuJoCo's and Pinocchio's model of one robot: at the keyframe ``key`` and
    at ``configurations`` random ones (joints uniform within their limits, or +-pi where unlimited; the base at a
    random pose), the world placement of every MuJoCo site that Pinocchio has as a frame (position [m] and
    rotation [rad], the angle of R_mj^T R_pin), the whole-body CoM [m], and, configuration-free, the total mass
    and every moving body's mass [kg] (a MuJoCo body with joints against the Pinocchio joint of its joint's name;
    a body without joints must be massless), plus the bodies' world CoM [m] and world inertia [kg m^2].

    Every MuJoCo body that Pinocchio has as a BODY frame of the same name (a URDF link, an MJCF body) is compared
    as a frame too. Returns a dict of those maxima, and the names of the frames compared."""
    import pinocchio as pin

    from walker.model.joint_map import JointMap

    jmap = JointMap.from_models(mj_model, pin_model)
    pdata = pin_model.createData()
    data = mujoco.MjData(mj_model)
    rng = np.random.default_rng(seed)
    pin_frames = {f.name for f in pin_model.frames}
    pin_bodies = {f.name for f in pin_model.frames if f.type == pin.FrameType.BODY}
    sites = [i for i in range(mj_model.nsite) if mj_model.site(i).name in pin_frames]
    named_bodies = [b for b in range(1, mj_model.nbody) if mj_model.body(b).name in pin_bodies]
    # each Pinocchio joint's body is the MuJoCo body of the joint of that name with the bodies below it that have no
    # joint of their own (static bodies: Pinocchio merges them into their parent joint, as MuJoCo's fusestatic)
    groups: dict[int, list[int]] = {}
    for b in range(1, mj_model.nbody):
        a = b
        while a > 0 and mj_model.body_jntnum[a] == 0:
            a = int(mj_model.body_parentid[a])
        j = 0 if a == 0 else int(pin_model.getJointId(mj_model.joint(int(mj_model.body_jntadr[a])).name))
        groups.setdefault(j, []).append(b)
    out = {"frame_position": 0.0, "frame_rotation": 0.0, "com": 0.0, "body_com": 0.0, "body_inertia": 0.0}
    qposes = [mj_model.key_qpos[mj_model.key(key).id].copy()]
    lo, hi = mj_model.jnt_range[:, 0], mj_model.jnt_range[:, 1]
    for _ in range(configurations):
        qpos = mj_model.qpos0.copy()
        for j in range(mj_model.njnt):
            adr = int(mj_model.jnt_qposadr[j])
            if int(mj_model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_FREE):
                qpos[adr : adr + 3] = rng.uniform(-1.0, 1.0, 3)
                quat = rng.normal(size=4)
                qpos[adr + 3 : adr + 7] = quat / np.linalg.norm(quat)
            elif mj_model.jnt_limited[j]:
                qpos[adr] = rng.uniform(lo[j], hi[j])
            else:
                qpos[adr] = rng.uniform(-np.pi, np.pi)
        qposes.append(qpos)
    for qpos in qposes:
        data.qpos[:] = qpos
        mujoco.mj_kinematics(mj_model, data)
        mujoco.mj_comPos(mj_model, data)
        q = jmap.qpos_to_q(qpos)
        pin.forwardKinematics(pin_model, pdata, q)
        pin.updateFramePlacements(pin_model, pdata)
        com = pin.centerOfMass(pin_model, pdata, q, False)
        out["com"] = max(out["com"], float(np.abs(data.subtree_com[1] - com).max()))
        for s in sites:
            M = pdata.oMf[pin_model.getFrameId(mj_model.site(s).name)]
            out["frame_position"] = max(out["frame_position"], float(np.abs(data.site_xpos[s] - M.translation).max()))
            R = data.site_xmat[s].reshape(3, 3).T @ M.rotation
            angle = float(np.linalg.norm(pin.log3(R)))
            out["frame_rotation"] = max(out["frame_rotation"], angle)
        for b in named_bodies:
            M = pdata.oMf[pin_model.getFrameId(mj_model.body(b).name, pin.FrameType.BODY)]
            out["frame_position"] = max(out["frame_position"], float(np.abs(data.xpos[b] - M.translation).max()))
            R = data.xmat[b].reshape(3, 3).T @ M.rotation
            out["frame_rotation"] = max(out["frame_rotation"], float(np.linalg.norm(pin.log3(R))))
        for j, members in groups.items():
            m = mj_model.body_mass[members]
            if j == 0 or m.sum() <= 0.0:
                continue
            c = (m @ data.xipos[members]) / m.sum()
            I_mj = np.zeros((3, 3))
            for b, mb in zip(members, m, strict=True):
                Rb = data.ximat[b].reshape(3, 3)
                d = data.xipos[b] - c
                I_mj += Rb @ np.diag(mj_model.body_inertia[b]) @ Rb.T + mb * (d @ d * np.eye(3) - np.outer(d, d))
            inertia = pin_model.inertias[j]
            oMi = pdata.oMi[j]
            out["body_com"] = max(out["body_com"], float(np.abs(c - oMi.act(inertia.lever)).max()))
            I_pin = oMi.rotation @ inertia.inertia @ oMi.rotation.T
            out["body_inertia"] = max(out["body_inertia"], float(np.abs(I_mj - I_pin).max()))
    body_mass = 0.0
    for j, members in groups.items():
        pin_mass = float(pin_model.inertias[j].mass)
        body_mass = max(body_mass, abs(float(mj_model.body_mass[members].sum()) - pin_mass))
    out["body_mass"] = body_mass
    out["mass"] = abs(float(mj_model.body_subtreemass[0]) - float(sum(i.mass for i in pin_model.inertias)))
    return out, [mj_model.site(s).name for s in sites] + [mj_model.body(b).name for b in named_bodies]
