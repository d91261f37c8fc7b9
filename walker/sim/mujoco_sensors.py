"""Reading a MuJoCo model's sensors into :class:`~walker.interfaces.SensorRecord`, plus the ground truth.

The robot model names its sensors by convention (see ``models/nao_like/README.md``): ``<Joint>_pos`` and
``<Joint>_vel`` per hinge joint, ``imu_quat``/``imu_gyro``/``imu_acc``, touch sensors ``LFsrFL`` ... ``RFsrRR`` and
contact sensors ``l_foot_contact``/``r_foot_contact`` (``data="found force torque pos"``, ``reduce="netforce"``).
Index arrays are built once; each read is a handful of numpy gathers.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import mujoco
import numpy as np

from walker.errors import ModelError
from walker.interfaces import FSR_ORDER, SensorRecord, new_sensor_record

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
        # offsets in a contact sensor's block (_CONTACT_LAYOUT): found, the force's z, the CoP (x, y, z)
        self._contact_take = np.array([sl.start + i for sl in self._contact for i in (0, 3, 7, 8, 9)], dtype=int)
        rid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root_body)
        if rid < 0:
            raise ModelError(f"the model has no body named {root_body!r}")
        self._root = rid
        # read(): one index array over every field, and each field's slice of the gathered vector
        parts = [
            self._q,
            self._dq,
            np.arange(self._quat.start, self._quat.stop),
            np.arange(self._gyro.start, self._gyro.stop),
            np.arange(self._acc.start, self._acc.stop),
            self._fsr["L"],
            self._fsr["R"],
        ]
        self._take = np.concatenate(parts).astype(int)
        bounds = np.cumsum([0] + [len(p) for p in parts])
        self._fields = tuple(slice(int(a), int(b)) for a, b in itertools.pairwise(bounds))

    def read(self, data: mujoco.MjData) -> SensorRecord:
        # one gather of every reading, then views of the gathered copy (the slices spelled out: no generator)
        v = data.sensordata[self._take]
        q, dq, quat, gyro, acc, fsr_l, fsr_r = self._fields
        return new_sensor_record(
            float(data.time), self.joint_names, v[q], v[dq], v[quat], v[gyro], v[acc], v[fsr_l], v[fsr_r]
        )

    def truth(self, data: mujoco.MjData) -> GroundTruth:
        (f_l, f_r), (cop_l, cop_r), zmp = self._contacts(data)
        return GroundTruth(
            com=data.subtree_com[self._root].copy(),
            zmp=np.array(zmp),
            foot_force=np.array([f_l, f_r]),
            foot_cop=np.array([cop_l, cop_r]),
        )

    def truth_values(self, data: mujoco.MjData) -> tuple[list[float], list[float], list[float]]:
        """The CoM (x, y, z), ZMP (x, y) and feet's vertical forces of :meth:`truth` as float lists (for a log
        row: no arrays, no :class:`GroundTruth`)."""
        forces, _, zmp = self._contacts(data)
        return data.subtree_com[self._root].tolist(), zmp, forces

    def _contacts(self, data: mujoco.MjData) -> tuple[list[float], list[list[float]], list[float]]:
        """Per-foot vertical contact forces, centres of pressure (NaN where no contact) and the ZMP, as floats."""
        # per foot: found, vertical force, CoP (x, y, z), gathered at once
        found_l, fz_l, x_l, y_l, z_l, found_r, fz_r, x_r, y_r, z_r = data.sensordata[self._contact_take].tolist()
        # the sensor reports the force on the first element (the foot): the floor pushes up, so -z
        f_l, cop_l = (-fz_l, [x_l, y_l, z_l]) if found_l > 0 else (0.0, [np.nan, np.nan, np.nan])
        f_r, cop_r = (-fz_r, [x_r, y_r, z_r]) if found_r > 0 else (0.0, [np.nan, np.nan, np.nan])
        total = f_l + f_r
        if total > 1e-6:
            # the force-weighted mean of the two feet's CoPs, a foot without contact counting zero (nansum)
            w_l, w_r = f_l / total, f_r / total
            zmp = [
                _nan0(w_l * cop_l[0]) + _nan0(w_r * cop_r[0]),
                _nan0(w_l * cop_l[1]) + _nan0(w_r * cop_r[1]),
            ]
        else:
            zmp = [np.nan, np.nan]
        return [f_l, f_r], [cop_l, cop_r], zmp


def _nan0(x: float) -> float:
    return 0.0 if x != x else x
