"""What the walker needs to know about a robot: kinematics, frame names, couplings, posture, stand pose.

Everything robot-specific of the walker is here; the controller itself is generic. :func:`nao_like_setup` builds
the setup of the ``nao_like`` model from its URDF (Pinocchio) and its stand keyframe.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from walker.estimation import SensorFrames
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
            max_iterations=iterations,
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


def nao_like_setup(model: str = "nao_like") -> RobotSetup:
    """The setup of the ``nao_like`` robot, standing in its ``stand`` posture with the soles at z = 0."""
    from walker.model import load_pinocchio, stand_posture

    pin_model = load_pinocchio(model)
    kin = RobotKinematics(pin_model)
    posture = stand_posture()
    q = pin.neutral(pin_model)
    for name, angle in posture.items():
        q[7 + kin.joint_names.index(name)] = angle
    kin.update(q)
    sole_z = kin.placement("l_sole").translation[2]
    q[2] -= sole_z
    from walker.model.nao_like_spec import fsr_load_points

    # The model's FSR touch volumes catch the sole-box corner contacts: their readings act at the corners
    # (model card, "How the FSRs split the load"), so the ZMP is computed from the corners.
    frames = SensorFrames(
        imu="imu",
        left_sole="l_sole",
        right_sole="r_sole",
        left_fsr=("LFsrFL", "LFsrFR", "LFsrRL", "LFsrRR"),
        right_fsr=("RFsrFL", "RFsrFR", "RFsrRL", "RFsrRR"),
        left_fsr_points=fsr_load_points("L"),
        right_fsr_points=fsr_load_points("R"),
    )
    legs = ("HipYawPitch", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")
    held = tuple(n for n in kin.joint_names if not any(n.endswith(j) for j in legs))
    from walker.model.generate import motor_of, servo_parameters
    from walker.model.nao_like_spec import JOINTS

    kp = np.array([servo_parameters(motor_of(n))["kp"] if JOINTS[n].actuated else 0.0 for n in kin.joint_names])
    kv = np.array([servo_parameters(motor_of(n))["kv"] if JOINTS[n].actuated else 0.0 for n in kin.joint_names])
    return RobotSetup(
        kinematics=kin,
        frames=frames,
        torso_frame="torso",
        coupled_joints=(("LHipYawPitch", "RHipYawPitch"),),
        held_joints=held,
        q_stand=q,
        servo_stiffness=kp,
        servo_damping=kv,
    )
