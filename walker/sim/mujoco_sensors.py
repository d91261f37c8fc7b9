"""Reading a MuJoCo model's sensors into :class:`~walker.interfaces.SensorRecord`, plus the ground truth.

The robot model names its sensors by convention (see ``models/nao_like/README.md``): ``<Joint>_pos`` and
``<Joint>_vel`` per hinge joint, ``imu_quat``/``imu_gyro``/``imu_acc``, touch sensors ``LFsrFL`` ... ``RFsrRR`` and
contact sensors ``l_foot_contact``/``r_foot_contact`` (``data="found force torque pos"``, ``reduce="netforce"``).
Index arrays are built once; each read is a handful of numpy gathers.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from walker.errors import ModelError
from walker.interfaces import FSR_ORDER, SensorRecord

_CONTACT_LAYOUT = {"found": 0, "force": slice(1, 4), "torque": slice(4, 7), "pos": slice(7, 10)}


def _sensor_slice(model: mujoco.MjModel, name: str) -> slice:
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
    if sid < 0:
        raise ModelError(f"the model has no sensor named {name!r}; sensors present: {sensor_names(model)}")
    adr, dim = int(model.sensor_adr[sid]), int(model.sensor_dim[sid])
    return slice(adr, adr + dim)


def sensor_names(model: mujoco.MjModel) -> list[str]:
    return [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, i) for i in range(model.nsensor)]


def hinge_joint_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """Names of the model's hinge and slide joints in qpos order (the encoders of the robot)."""
    names = []
    for j in range(model.njnt):
        if int(model.jnt_type[j]) in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            names.append(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j))
    return tuple(names)


@dataclass(frozen=True)
class GroundTruth:
    """What the simulator knows and the controller must not: used for logging and metrics only."""

    com: np.ndarray  # [m] (3,) whole-body CoM, world
    zmp: np.ndarray  # [m] (2,) centre of pressure of all foot contacts, world (NaN when airborne)
    foot_force: np.ndarray  # [N] (2,) vertical contact force on the left and right foot
    foot_cop: np.ndarray  # [m] (2, 3) per-foot centre of pressure (NaN where no contact)


class MujocoSensors:
    """Gathers sensor values from ``mjData`` after ``mj_step1`` (so they describe ``data.time``)."""

    def __init__(self, model: mujoco.MjModel, root_body: str = "torso") -> None:
        self.model = model
        self.joint_names = hinge_joint_names(model)
        pos_idx, vel_idx = [], []
        for name in self.joint_names:
            pos_idx.append(_sensor_slice(model, f"{name}_pos").start)
            vel_idx.append(_sensor_slice(model, f"{name}_vel").start)
        self._q = np.array(pos_idx, dtype=int)
        self._dq = np.array(vel_idx, dtype=int)
        self._quat = _sensor_slice(model, "imu_quat")
        self._gyro = _sensor_slice(model, "imu_gyro")
        self._acc = _sensor_slice(model, "imu_acc")
        self._fsr = {
            side: np.array([_sensor_slice(model, f"{side}Fsr{k}").start for k in FSR_ORDER]) for side in ("L", "R")
        }
        self._contact = [_sensor_slice(model, f"{s}_foot_contact") for s in ("l", "r")]
        rid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root_body)
        if rid < 0:
            raise ModelError(f"the model has no body named {root_body!r}")
        self._root = rid

    def read(self, data: mujoco.MjData) -> SensorRecord:
        s = data.sensordata
        return SensorRecord(
            t=float(data.time),
            joint_names=self.joint_names,
            q=s[self._q].copy(),
            dq=s[self._dq].copy(),
            imu_quat=s[self._quat].copy(),
            imu_gyro=s[self._gyro].copy(),
            imu_acc=s[self._acc].copy(),
            fsr_left=s[self._fsr["L"]].copy(),
            fsr_right=s[self._fsr["R"]].copy(),
        )

    def truth(self, data: mujoco.MjData) -> GroundTruth:
        s = data.sensordata
        forces = np.zeros(2)
        cops = np.full((2, 3), np.nan)
        for i, sl in enumerate(self._contact):
            block = s[sl]
            if block[_CONTACT_LAYOUT["found"]] > 0:
                # the sensor reports the force on the first element (the foot): the floor pushes up, so -z
                forces[i] = -block[_CONTACT_LAYOUT["force"]][2]
                cops[i] = block[_CONTACT_LAYOUT["pos"]]
        total = forces.sum()
        if total > 1e-6:
            w = forces / total
            zmp = np.nansum(cops[:, :2] * w[:, None], axis=0)
        else:
            zmp = np.full(2, np.nan)
        return GroundTruth(com=data.subtree_com[self._root].copy(), zmp=zmp, foot_force=forces, foot_cop=cops)
