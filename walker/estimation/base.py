"""Floating-base reconstruction and measured CoM from joint encoders, the IMU and the support foot.

A humanoid's base pose is not measured. It is rebuilt from three things the robot does know:

* the joint angles (encoders), which give every frame relative to the base: ``base_T_frame(q_joints)``;
* the IMU orientation ``R_world_imu`` (torso attitude), which fixes the base orientation through the IMU's
  mounting, ``R_world_base = R_world_imu base_R_imu^T``;
* the support sole's world position ``p_world_sole`` (where the foot was planned, or where it touched down),
  which fixes the base position: ``p_world_base = p_world_sole - R_world_base base_p_sole``.

Then every world position is ``p_world_x = p_world_base + R_world_base base_p_x``; in particular the measured
CoM ``c = p_world_base + R_world_base base_c(q_joints)``. One forward pass with the base at the origin gives
all of it, so the reconstruction costs a single kinematics update, compiled over Pinocchio's C++ API
(native/base.cpp, docs/native.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import pinocchio as pin

from walker.errors import ConfigError
from walker.frozen import frozen_result, make
from walker.gait.footsteps import Side
from walker.kinematics import native
from walker.kinematics.robot import RobotKinematics


class RecordJointOrder:
    """Maps a sensor record's joint order onto a robot's (missing joints: an error; extra ones: ignored);
    ``source`` names what the values come from in that error (a servo command, say)."""

    def __init__(self, robot: RobotKinematics, names: Sequence[str], source: str = "the sensor record") -> None:
        names = tuple(names)
        index = {n: i for i, n in enumerate(names)}
        missing = [j for j in robot.joint_names if j not in index]
        if missing:
            raise ConfigError(f"{source} lacks {len(missing)} joint(s) of the model: {', '.join(missing)}")
        self.names = names
        self.take = np.array([index[j] for j in robot.joint_names], dtype=int)

    def __call__(self, values: np.ndarray) -> np.ndarray:
        v = np.asarray(values, dtype=float)
        if v.shape != (len(self.names),):
            raise ConfigError(f"joint vector has shape {v.shape}; the record names {len(self.names)} joints")
        return v[self.take]


@frozen_result  # built by FloatingBaseEstimator.update
@dataclass(frozen=True)
class BaseEstimate:
    """The reconstructed floating base and what follows from it, world frame."""

    R_world_base: np.ndarray  # (3, 3)
    p_world_base: np.ndarray  # [m] (3,)
    com: np.ndarray  # [m] (3,) measured CoM
    joints: np.ndarray  # [rad] joint angles in the robot's joint order

    @cached_property
    def q(self) -> np.ndarray:
        """Full configuration (Pinocchio order: base position, quaternion (x, y, z, w), joints); built on first
        access (a control tick does not need it)."""
        return np.concatenate((self.p_world_base, pin.Quaternion(self.R_world_base).coeffs(), self.joints))

    def to_world(self, p_base: np.ndarray) -> np.ndarray:
        """World position(s) of point(s) given in the base frame, shape (3,) or (n, 3)."""
        return self.p_world_base + np.asarray(p_base) @ self.R_world_base.T


class FloatingBaseEstimator:
    """Rebuilds the base from encoders, IMU and a support sole (module docstring).

    The kinematics are compiled (``walker._native.BaseKinematics``, native/base.cpp): one call per update runs
    Pinocchio's forward pass, CoM and frame placements with the base at the origin and returns the world frame
    results; this class names the frames, lays out the points and builds the results.

    Args:
        robot: the robot's kinematics; extra frames (FSRs) must already be in its model.
        imu_frame, left_sole, right_sole: frame names.
        points: names of further frames whose world positions every update should return (e.g. FSRs).
    """

    def __init__(
        self,
        robot: RobotKinematics,
        imu_frame: str,
        left_sole: str,
        right_sole: str,
        points: Sequence[str] = (),
    ) -> None:
        self.robot = robot
        self._imu = robot.frame_id(imu_frame)
        self._sole = {"left": robot.frame_id(left_sole), "right": robot.frame_id(right_sole)}
        self._support_index = {"left": 0, "right": 1}
        self.point_names = tuple(points)
        # Points on a sole's body (FSRs) are rigid in that sole frame: they are placed at their offsets in it (one
        # sole placement per foot); any other point is its own frame's origin. Per point: the side it is rigid on
        # (-1: none), its frame and its offset in the sole frame.
        frames = robot.model.frames
        fids = [robot.frame_id(p) for p in self.point_names]
        self._sides = [-1] * len(fids)
        self._frames = fids
        self._offsets = np.zeros((len(fids), 3))
        for k, sid in enumerate(self._sole.values()):
            sole = frames[sid]
            for i, fid in enumerate(fids):
                if frames[fid].parentJoint == sole.parentJoint:
                    self._sides[i] = k
                    self._offsets[i] = sole.placement.actInv(frames[fid].placement.translation)
        self._kernel = self._build_kernel()

    def _build_kernel(self) -> Any:
        """The compiled kinematics on the robot's own model (frames included), with this object's points."""
        kernel = native.load().BaseKinematics(
            self.robot.model.saveToString(), self._imu, self._sole["left"], self._sole["right"]
        )
        kernel.set_points(self._sides, self._frames, self._offsets)
        return kernel

    def __getstate__(self) -> dict:
        # the compiled kinematics are rebuilt by a copy (deepcopy, pickle) from the model and the points
        state = self.__dict__.copy()
        state["_kernel"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._kernel = self._build_kernel()

    def set_sole_points(self, side: Side, rows: np.ndarray, offsets: np.ndarray) -> None:
        """Make points ``rows`` rigid on sole ``side`` at ``offsets`` (n, 3) in the sole frame, replacing where
        their frames are (e.g. where a simulated sole really carries the load an FSR reads)."""
        if side not in self._sole:
            raise ConfigError(f"side = {side!r}; valid choices: 'left', 'right'")
        rows = np.asarray(rows, dtype=int)
        offsets = np.asarray(offsets, dtype=float).reshape(len(rows), 3)
        if np.any(rows < 0) or np.any(rows >= len(self.point_names)):
            raise ConfigError(f"point rows {rows.tolist()} out of range 0..{len(self.point_names) - 1}")
        for i, offset in zip(rows.tolist(), offsets, strict=True):
            self._sides[i] = self._support_index[side]
            self._offsets[i] = offset
        self._kernel.set_points(self._sides, self._frames, self._offsets)

    def update(
        self,
        joints: np.ndarray,
        imu_quat_wxyz: Sequence[float] | np.ndarray,
        support: Side,
        p_world_sole: Sequence[float] | np.ndarray,
    ) -> tuple[BaseEstimate, dict[str, np.ndarray], np.ndarray]:
        """Reconstruct the base with ``support``'s sole at ``p_world_sole``.

        Args:
            joints: [rad] joint angles in the robot's joint order.
            imu_quat_wxyz: IMU orientation in the world, (w, x, y, z) (normalised here).
            support: the sole whose world position is known.
            p_world_sole: [m] (3,) its world position.

        Returns:
            the base estimate; the world placements (4x4 homogeneous) of both soles, by side; and the world
            positions of the extra points, shape (n_points, 3).
        """
        index = self._support_index.get(support)
        if index is None:
            raise ConfigError(f"support = {support!r}; valid choices: 'left', 'right'")
        joints = np.array(joints, dtype=float)
        try:
            R, p_base, com, left, right, pts = self._kernel.update(joints, imu_quat_wxyz, index, p_world_sole)
        except (TypeError, ValueError) as exc:
            raise ConfigError(str(exc)) from None
        base = make(BaseEstimate, {"R_world_base": R, "p_world_base": p_base, "com": com, "joints": joints})
        return base, {"left": left, "right": right}, pts
