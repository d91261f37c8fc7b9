"""What the walker needs to know about a robot: kinematics, frame names, couplings, posture, stand pose.

Everything robot-specific of the walker is here; the controller itself is generic. A robot enters the walker
through its description only: :func:`walker.robots.load_robot` builds its :class:`RobotSetup`
(``load_robot("nao_like").setup``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from walker.balance.limits import SoleRectangle
from walker.errors import ConfigError
from walker.estimation import SensorFrames
from walker.gait import FootstepPlan, FootstepPlanner, WalkCommand
from walker.kinematics import IKConfig, RobotKinematics


@dataclass(frozen=True)
class RobotSetup:
    kinematics: RobotKinematics
    frames: SensorFrames  # imu, soles, FSR frames
    torso_frame: str
    coupled_joints: tuple[tuple[str, str], ...]  # joints driven by one motor (q_a == q_b)
    held_joints: tuple[str, ...]  # arms and head: held at their stand angles during walking
    q_stand: np.ndarray  # Pinocchio configuration of the stand pose, soles on the ground at z = 0
    # [N m/rad] (n_joints,) position-servo stiffness kp per joint (kinematics joint order; 0 = no own motor),
    # from the robot's spec: the walker's compliance feedforward divides the expected joint torques by it
    servo_stiffness: np.ndarray | None = None
    # [N m s/rad] (n_joints,) the servos' velocity gain kv (tau = kp (q_target - q) - kv dq): a joint moving at dq
    # lags its target by kv dq / kp, which the walker's velocity feedforward adds back
    servo_damping: np.ndarray | None = None
    # [-] the IK's weights on the torso orientation and on the held joints' posture (errors in radians), which a
    # robot's size scales against the CoM and sole tasks' (errors in metres; walker.robots.derive)
    weight_torso: float = 1.0
    weight_posture: float = 0.1
    # the IK starts each tick from its last two solutions extrapolated (True) or from the last one: extrapolating
    # carries on any motion its tasks leave free (a pelvis turning about the vertical between two fixed soles)
    ik_extrapolate: bool = True

    def ik_config(self, iterations: int) -> IKConfig:
        posture = tuple(
            (name, float(self.q_stand[7 + self.kinematics.joint_names.index(name)])) for name in self.held_joints
        )
        return IKConfig(
            self.frames.left_sole,
            self.frames.right_sole,
            self.torso_frame,
            coupled_joints=self.coupled_joints,
            posture=posture,
            weight_torso=self.weight_torso,
            weight_posture=self.weight_posture,
            max_iterations=iterations,
            extrapolate=self.ik_extrapolate,
        )

    def sole_positions(self, q: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """World positions of both sole frames at ``q`` (default the stand pose)."""
        kin = self.kinematics
        kin.update(self.q_stand if q is None else q)
        return {
            side: kin.placement(name).translation.copy()
            for side, name in (("left", self.frames.left_sole), ("right", self.frames.right_sole))
        }

    def com(self, q: np.ndarray | None = None) -> np.ndarray:
        kin = self.kinematics
        kin.update(self.q_stand if q is None else q)
        return kin.com().copy()

    def sole_boxes(self) -> dict[str, tuple[float, float, float, float]]:
        """side -> (x_lo, x_hi, y_lo, y_hi) [m] the rectangle of the sole's force sensors in the sole frame."""
        out = {}
        for side, pts in (("left", self.frames.left_fsr_points), ("right", self.frames.right_fsr_points)):
            if pts is None:
                raise ConfigError(f"the robot setup has no {side} sole points (SensorFrames.{side}_fsr_points)")
            a = np.asarray(pts)
            out[side] = (float(a[:, 0].min()), float(a[:, 0].max()), float(a[:, 1].min()), float(a[:, 1].max()))
        return out

    def sole(self, margin: float = 0.01) -> SoleRectangle:
        """The left sole's rectangle around its sole frame (a right sole is its mirror image), from the sole points,
        shrunk by ``margin`` [m] on every side."""
        x_lo, x_hi, y_lo, y_hi = self.sole_boxes()["left"]
        return SoleRectangle(front=x_hi, back=-x_lo, inner=-y_lo, outer=y_hi, margin=margin)

    def servo_lags(self) -> np.ndarray:
        """[s] (n_joints,) each joint's position-servo lag kv / kp: how far it trails a target moving at a steady
        rate, over that rate (0 where the setup has no servo data or a joint no motor of its own; a coupled joint
        takes its driver's)."""
        n = self.kinematics.n_joints
        if self.servo_stiffness is None or self.servo_damping is None:
            return np.zeros(n)
        kp = np.asarray(self.servo_stiffness, dtype=float)
        lag = np.divide(np.asarray(self.servo_damping, dtype=float), kp, out=np.zeros_like(kp), where=kp > 0.0)
        for a, b in self.coupled_joints:
            lag[self.kinematics.joint_index(b)] = lag[self.kinematics.joint_index(a)]
        return lag

    def plan_walk(
        self,
        command: WalkCommand | Sequence[tuple[float, WalkCommand]],
        t_end: float,
        t_start: float = 0.5,
        standing_time: float | None = None,
    ) -> FootstepPlan:
        """The footsteps of ``command`` (or a schedule of them) from the stand pose's soles: from ``t_start``,
        standing again by ``t_end`` [s]; ``standing_time`` as :class:`walker.gait.FootstepPlanner` takes it
        (``t_start=0, standing_time=0.5`` is the plan of a scenario's walk, ``walker walk``)."""
        soles = self.sole_positions()
        return (
            FootstepPlanner(standing_time=standing_time)
            .plan(
                command,
                left=(soles["left"][0], soles["left"][1], 0.0),
                right=(soles["right"][0], soles["right"][1], 0.0),
                t_start=t_start,
                duration=t_end - t_start,
            )
            .footsteps
        )
