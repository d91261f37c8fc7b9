"""Mapping configurations and velocities between MuJoCo (qpos/qvel) and Pinocchio (q/v).

Both models have a floating base followed by the 24 hinge joints, but they differ in three ways:

* joint order: MuJoCo follows the MJCF body tree, Pinocchio's URDF parser its own traversal, so the hinge joints
  are gathered by name;
* base orientation: MuJoCo stores the quaternion as (w, x, y, z), Pinocchio as (x, y, z, w);
* base linear velocity: MuJoCo's free joint gives it in the world frame, Pinocchio's free flyer in the base
  (local) frame, v_pin = R^T v_mj with R the base orientation. Angular velocity is local in both.

This module never imports MuJoCo: :meth:`JointMap.from_models` reads the compiled ``mujoco.MjModel`` through its
attributes (``njnt``, ``jnt_type``, ``jnt_qposadr``, ``jnt_dofadr``, ``joint(i).name``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from walker.errors import ModelError

_MJ_FREE, _MJ_HINGE = 0, 3  # mujoco.mjtJoint.mjJNT_FREE / mjJNT_HINGE


def quat_wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    return np.asarray(q, dtype=float)[[1, 2, 3, 0]]


def quat_xyzw_to_wxyz(q: np.ndarray) -> np.ndarray:
    return np.asarray(q, dtype=float)[[3, 0, 1, 2]]


def quat_product(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float, float]:
    """Hamilton product of two (w, x, y, z) quaternions given as floats."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_wxyz_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z) (normalised first)."""
    a = np.asarray(q, dtype=float)
    w, x, y, z = a.tolist()
    return unit_quat_matrix(a, w, x, y, z)


def unit_quat_matrix(a: np.ndarray, w: float, x: float, y: float, z: float) -> np.ndarray:
    """:func:`quat_wxyz_to_matrix` of the float64 (4,) array ``a`` whose entries are ``w, x, y, z`` (a caller that
    has them as floats already)."""
    # np.linalg.norm of a vector is sqrt(a.dot(a)); the entries as floats make the division and the nine
    # products cheap (each the number numpy's elementwise operation gives)
    n = math.sqrt(float(a.dot(a)))
    w, x, y, z = w / n, x / n, y / n, z / n
    # one flat list reshaped: the same C-ordered (3, 3) array as from nested rows, built faster
    return np.array(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ]
    ).reshape(3, 3)


@dataclass(frozen=True)
class JointMap:
    """Index maps between MuJoCo and Pinocchio for a free-floating robot with 1-DoF joints.

    ``joint_names`` is the canonical order (MuJoCo's qpos order); ``mj_qpos[i]``/``mj_dof[i]`` and
    ``pin_q[i]``/``pin_v[i]`` are the addresses of joint ``joint_names[i]`` in each model's vectors.
    """

    joint_names: tuple[str, ...]
    mj_qpos: np.ndarray  # (n,) int
    mj_dof: np.ndarray  # (n,) int
    pin_q: np.ndarray  # (n,) int
    pin_v: np.ndarray  # (n,) int
    mj_base_qpos: int = 0
    mj_base_dof: int = 0
    pin_base_q: int = 0
    pin_base_v: int = 0

    @property
    def nq(self) -> int:
        return 7 + len(self.joint_names)

    @property
    def nv(self) -> int:
        return 6 + len(self.joint_names)

    @classmethod
    def from_models(cls, mj_model: Any, pin_model: Any) -> JointMap:
        """Build the map from a compiled ``mujoco.MjModel`` and a ``pin.Model`` (free flyer + 1-DoF joints).

        Raises:
            ModelError: the models do not have a free base and the same set of 1-DoF joints.
        """
        mj_joints: dict[str, tuple[int, int]] = {}
        mj_base = None
        for j in range(mj_model.njnt):
            kind = int(mj_model.jnt_type[j])
            name = mj_model.joint(j).name
            if kind == _MJ_FREE:
                if mj_base is not None:
                    raise ModelError("the MuJoCo model has more than one free joint")
                mj_base = (int(mj_model.jnt_qposadr[j]), int(mj_model.jnt_dofadr[j]))
            elif kind == _MJ_HINGE:
                mj_joints[name] = (int(mj_model.jnt_qposadr[j]), int(mj_model.jnt_dofadr[j]))
            else:
                raise ModelError(f"MuJoCo joint {name!r} is neither free nor a hinge (type {kind})")
        if mj_base is None:
            raise ModelError("the MuJoCo model has no free joint (floating base)")

        pin_joints: dict[str, tuple[int, int]] = {}
        pin_base = None
        for j in range(1, pin_model.njoints):
            joint = pin_model.joints[j]
            name = pin_model.names[j]
            if joint.shortname() == "JointModelFreeFlyer":
                pin_base = (int(joint.idx_q), int(joint.idx_v))
            elif joint.nq == 1 and joint.nv == 1:
                pin_joints[name] = (int(joint.idx_q), int(joint.idx_v))
            else:
                raise ModelError(f"Pinocchio joint {name!r} ({joint.shortname()}) is not a 1-DoF joint")
        if pin_base is None:
            raise ModelError("the Pinocchio model has no free-flyer joint")
        if set(mj_joints) != set(pin_joints):
            only_mj = sorted(set(mj_joints) - set(pin_joints))
            only_pin = sorted(set(pin_joints) - set(mj_joints))
            raise ModelError(
                f"MuJoCo and Pinocchio joints differ: only in MuJoCo {only_mj}, only in Pinocchio {only_pin}"
            )
        names = tuple(sorted(mj_joints, key=lambda n: mj_joints[n][0]))
        return cls(
            joint_names=names,
            mj_qpos=np.array([mj_joints[n][0] for n in names]),
            mj_dof=np.array([mj_joints[n][1] for n in names]),
            pin_q=np.array([pin_joints[n][0] for n in names]),
            pin_v=np.array([pin_joints[n][1] for n in names]),
            mj_base_qpos=mj_base[0],
            mj_base_dof=mj_base[1],
            pin_base_q=pin_base[0],
            pin_base_v=pin_base[1],
        )

    # --- configurations ---------------------------------------------------------------------------------------
    def qpos_to_q(self, qpos: np.ndarray) -> np.ndarray:
        """MuJoCo qpos -> Pinocchio q (base position, quaternion reordered to (x, y, z, w), joints by name)."""
        qpos = np.asarray(qpos, dtype=float)
        q = np.empty(self.nq)
        b, pb = self.mj_base_qpos, self.pin_base_q
        q[pb : pb + 3] = qpos[b : b + 3]
        q[pb + 3 : pb + 7] = quat_wxyz_to_xyzw(qpos[b + 3 : b + 7])
        q[self.pin_q] = qpos[self.mj_qpos]
        return q

    def q_to_qpos(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        qpos = np.empty(self.nq)
        b, pb = self.mj_base_qpos, self.pin_base_q
        qpos[b : b + 3] = q[pb : pb + 3]
        qpos[b + 3 : b + 7] = quat_xyzw_to_wxyz(q[pb + 3 : pb + 7])
        qpos[self.mj_qpos] = q[self.pin_q]
        return qpos

    # --- velocities -------------------------------------------------------------------------------------------
    def qvel_to_v(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """MuJoCo qvel -> Pinocchio v: base linear velocity rotated into the base frame (v = R^T v_world)."""
        qvel = np.asarray(qvel, dtype=float)
        rot = quat_wxyz_to_matrix(np.asarray(qpos, dtype=float)[self.mj_base_qpos + 3 : self.mj_base_qpos + 7])
        v = np.empty(self.nv)
        b, pb = self.mj_base_dof, self.pin_base_v
        v[pb : pb + 3] = rot.T @ qvel[b : b + 3]
        v[pb + 3 : pb + 6] = qvel[b + 3 : b + 6]
        v[self.pin_v] = qvel[self.mj_dof]
        return v

    def v_to_qvel(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Pinocchio v -> MuJoCo qvel: base linear velocity rotated into the world frame (v_world = R v)."""
        v = np.asarray(v, dtype=float)
        pb = self.pin_base_q
        rot = quat_wxyz_to_matrix(quat_xyzw_to_wxyz(np.asarray(q, dtype=float)[pb + 3 : pb + 7]))
        qvel = np.empty(self.nv)
        b, vb = self.mj_base_dof, self.pin_base_v
        qvel[b : b + 3] = rot @ v[vb : vb + 3]
        qvel[b + 3 : b + 6] = v[vb + 3 : vb + 6]
        qvel[self.mj_dof] = v[self.pin_v]
        return qvel

    # --- joint angles by name ---------------------------------------------------------------------------------
    def joint_vector(self, angles: Mapping[str, float], order: Sequence[str] | None = None) -> np.ndarray:
        """Angles by name -> array in ``order`` (default: :attr:`joint_names`); unknown or missing names raise."""
        order = self.joint_names if order is None else tuple(order)
        unknown = sorted(set(angles) - set(self.joint_names))
        missing = [n for n in order if n not in angles]
        if unknown or missing:
            raise ModelError(
                f"joint angles: unknown {unknown}, missing {missing}; joints: {', '.join(self.joint_names)}"
            )
        return np.array([float(angles[n]) for n in order])

    def pin_configuration(
        self, angles: Mapping[str, float], base_position=(0.0, 0.0, 0.0), base_quat_wxyz=(1.0, 0.0, 0.0, 0.0)
    ) -> np.ndarray:
        """Pinocchio q from joint angles by name and a base pose (quaternion given as (w, x, y, z))."""
        qpos = np.zeros(self.nq)
        b = self.mj_base_qpos
        qpos[b : b + 3] = base_position
        qpos[b + 3 : b + 7] = base_quat_wxyz
        qpos[self.mj_qpos] = self.joint_vector(angles)
        return self.qpos_to_q(qpos)
