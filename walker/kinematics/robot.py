"""A robot-agnostic Pinocchio wrapper for floating-base humanoids.

Conventions (Pinocchio's): the configuration is q = (p_world_base (3), quat_world_base (x, y, z, w), joint
angles in model order); the velocity is v = (base linear velocity, base angular velocity) in the *base* frame
followed by the joint rates. Every non-root joint must have one degree of freedom (revolute or prismatic with
limits), which is what humanoid URDFs and MJCFs use; joint angles then sit at q[7:] in model order and their
rates at v[6:].

Frame Jacobians are given in ``LOCAL_WORLD_ALIGNED`` form: the rows map v to (linear velocity of the frame
origin, angular velocity), both expressed in the world frame, the form whose errors are plain world-frame
differences.

Building (:meth:`RobotKinematics.__init__`) checks the model; running is :meth:`update` (one forward pass with
joint Jacobians, frame placements and the CoM) followed by cheap queries of that pass.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import numpy as np
import pinocchio as pin

from walker.errors import ConfigError, ModelError

_POSITION = pin.KinematicLevel.POSITION


def _list(names: Sequence[str], limit: int = 60) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f", ... ({len(names) - limit} more)" if len(names) > limit else "")


class RobotKinematics:
    """Kinematics and CoM of a humanoid with a free-flyer root joint.

    Args:
        model: a Pinocchio model whose joint 1 is a ``JointModelFreeFlyer`` and whose other joints have one
            degree of freedom. Add extra frames (sensor points) to the model before building this object.
    """

    def __init__(self, model: pin.Model) -> None:
        if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
            root = model.joints[1].shortname() if model.njoints > 1 else "none"
            raise ModelError(
                f"RobotKinematics needs a free-flyer root joint (build the model with "
                f"pin.JointModelFreeFlyer()); joint 1 is {root}"
            )
        for j in range(2, model.njoints):
            if model.nqs[j] != 1 or model.nvs[j] != 1:
                raise ModelError(
                    f"joint {model.names[j]!r} has nq = {model.nqs[j]}, nv = {model.nvs[j]}; "
                    f"RobotKinematics supports one-degree-of-freedom joints only"
                )
        self.model = model
        self.data = model.createData()
        self.joint_names: tuple[str, ...] = tuple(model.names[j] for j in range(2, model.njoints))
        self._joint_index = {n: i for i, n in enumerate(self.joint_names)}
        self.frame_names: tuple[str, ...] = tuple(f.name for f in model.frames)
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        self.lower_limits = np.array(model.lowerPositionLimit[7:], dtype=float)
        self.upper_limits = np.array(model.upperPositionLimit[7:], dtype=float)
        self._q: np.ndarray | None = None
        self._q_shape = (model.nq,)
        self._jacobians = False

    @classmethod
    def from_urdf(cls, path: str | os.PathLike[str]) -> RobotKinematics:
        """Load a URDF with a free-flyer root (kinematics and inertias only; meshes are not needed)."""
        if not os.path.isfile(path):
            raise ModelError(f"URDF file not found: {path}")
        try:
            model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"could not load URDF {path}: {exc}") from None
        return cls(model)

    # ------------------------------------------------------------------------------------------- names

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def frame_id(self, name: str) -> int:
        """Index of the frame ``name``; the error lists every valid frame name."""
        if not isinstance(name, str) or not self.model.existFrame(name):
            raise ConfigError(f"unknown frame {name!r}; valid frames: {_list(self.frame_names)}")
        return int(self.model.getFrameId(name))

    def joint_index(self, name: str) -> int:
        """Position of joint ``name`` in :attr:`joint_names` (its angle is q[7 + i], its rate v[6 + i])."""
        try:
            return self._joint_index[name]
        except (KeyError, TypeError):
            raise ConfigError(f"unknown joint {name!r}; valid joints: {_list(self.joint_names)}") from None

    # -------------------------------------------------------------------------------------------
    # configurations

    def configuration(
        self,
        joints: np.ndarray | Mapping[str, float] | None = None,
        p_world_base: Sequence[float] = (0.0, 0.0, 0.0),
        R_world_base: np.ndarray | None = None,
    ) -> np.ndarray:
        """A full configuration from the base pose and joint angles (array in :attr:`joint_names` order, or a
        mapping name -> angle whose missing joints are zero)."""
        q = pin.neutral(self.model)
        q[:3] = np.asarray(p_world_base, dtype=float)
        if R_world_base is not None:
            q[3:7] = pin.Quaternion(np.asarray(R_world_base, dtype=float)).normalized().coeffs()
        if isinstance(joints, Mapping):
            for name, value in joints.items():
                q[7 + self.joint_index(name)] = float(value)
        elif joints is not None:
            arr = np.asarray(joints, dtype=float)
            if arr.shape != (self.n_joints,):
                raise ConfigError(
                    f"joint vector has shape {arr.shape}; expected ({self.n_joints},) in the order "
                    f"of RobotKinematics.joint_names"
                )
            q[7:] = arr
        return q

    def check_configuration(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.model.nq,):
            raise ConfigError(f"configuration has shape {q.shape}; expected ({self.model.nq},)")
        return q

    # ------------------------------------------------------------------------------------------- running

    def update(self, q: np.ndarray, jacobians: bool = True) -> None:
        """One forward pass at ``q``: placements of every frame, the CoM and, if asked, the Jacobians."""
        if not isinstance(q, np.ndarray) or q.shape != self._q_shape:
            q = self.check_configuration(q)
        m, d = self.model, self.data
        if jacobians:
            pin.computeJointJacobians(m, d, q)
            pin.jacobianCenterOfMass(m, d, False)  # uses the joint Jacobians just computed; also sets d.com[0]
        else:
            pin.forwardKinematics(m, d, q)
            pin.centerOfMass(m, d, _POSITION, False)  # from the kinematics just computed
        pin.updateFramePlacements(m, d)
        self._q = q
        self._jacobians = jacobians

    def _need(self, jacobians: bool = False) -> None:
        if self._q is None or (jacobians and not self._jacobians):
            raise ConfigError("call RobotKinematics.update(q) first" + (" with jacobians=True" if jacobians else ""))

    def com(self) -> np.ndarray:
        """[m] CoM in the world at the last update."""
        self._need()
        return self.data.com[0].copy()

    def com_jacobian(self) -> np.ndarray:
        """(3, nv) d(CoM)/dv at the last update."""
        self._need(True)
        return self.data.Jcom.copy()

    def placement(self, frame: str | int) -> pin.SE3:
        """World placement of a frame at the last update."""
        self._need()
        fid = self.frame_id(frame) if isinstance(frame, str) else frame
        return pin.SE3(self.data.oMf[fid])

    def frame_jacobian(self, frame: str | int) -> np.ndarray:
        """(6, nv) LOCAL_WORLD_ALIGNED Jacobian of a frame at the last update."""
        self._need(True)
        fid = self.frame_id(frame) if isinstance(frame, str) else frame
        return pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)

    # ------------------------------------------------------------------------------------------- pure helpers

    def com_at(self, q: np.ndarray) -> np.ndarray:
        self.update(q, jacobians=False)
        return self.com()

    def placement_at(self, q: np.ndarray, frame: str | int) -> pin.SE3:
        self.update(q, jacobians=False)
        return self.placement(frame)


def flat_on_ground(M: pin.SE3) -> pin.SE3:
    """``M`` put flat on the ground: its origin at z = 0, its rotation reduced to its yaw (:func:`sole_placement`)."""
    yaw = float(np.arctan2(M.rotation[1, 0], M.rotation[0, 0]))
    return sole_placement(float(M.translation[0]), float(M.translation[1]), 0.0, yaw)


def sole_placement(x: float, y: float, z: float = 0.0, yaw: float = 0.0) -> pin.SE3:
    """A sole frame parallel to the ground: rotation about world z by ``yaw``, origin at (x, y, z)."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return pin.SE3(R, np.array([x, y, z], dtype=float))
