"""The last stages of the walker's tick: body targets, whole-body IK, servo targets.

From the LIPM body's next state and the feet at the same time, the whole robot's CoM target is
(m_b c_b + m_f sum_i x_i) / M at the stand CoM's height (:mod:`walker.control.body_model`), led along the CoM
velocity by ``com_feedforward`` seconds; the soles' targets are the feet trajectory's poses, flat on the ground;
the torso stays upright. The IK's joint angles become servo targets with the velocity and servo-compliance
feedforwards (:mod:`walker.control.servo_targets`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from walker.control.config import WalkerConfig
from walker.control.robot_setup import RobotSetup
from walker.control.servo_targets import ServoTargets
from walker.frozen import make
from walker.gait import FootPose
from walker.kinematics import IKResult, IKTarget, WholeBodyIK, sole_placement

# IKTarget's fields in order, the torso upright with its yaw free (the com and soles are set per tick)
_NO_TORSO = {"com": None, "left_sole": None, "right_sole": None, "torso_rotation": None, "torso_yaw": None}


class WholeBody:
    """Body targets -> IK -> servo targets for one robot (module docstring)."""

    def __init__(self, robot: RobotSetup, config: WalkerConfig) -> None:
        kin = robot.kinematics
        self.config = config
        self.ik = WholeBodyIK(kin, robot.ik_config(config.ik_iterations), robot.q_stand.copy())
        self.com_height = float(robot.com()[2])
        self.joint_names = kin.joint_names
        lag_gain = None  # a servo's steady lag kv / kp behind a moving target, times the feedforward's share
        if config.velocity_feedforward and robot.servo_stiffness is not None and robot.servo_damping is not None:
            lag_gain = config.velocity_feedforward * robot.servo_lags()
        self.servo = ServoTargets(
            self.ik,
            config.control_dt,
            lag_gain,
            robot.servo_stiffness if config.servo_feedforward else None,
            robot.coupled_joints,
            config.servo_feedforward,
            config.gravity,
            config.com_height,
        )
        self._soles: dict[tuple[float, float, float, float], pin.SE3] = {}
        self.last: IKResult | None = None

    def _sole(self, pose: FootPose) -> pin.SE3:
        """The IK's sole placement of a foot pose (a stance foot keeps its pose for many ticks: built once)."""
        key = (pose.x, pose.y, pose.z, pose.yaw)
        placement = self._soles.get(key)
        if placement is None:
            if len(self._soles) > 64:
                self._soles.clear()
            placement = self._soles[key] = sole_placement(*key)
        return placement

    def command(
        self,
        com: np.ndarray,
        com_velocity: np.ndarray,
        left: FootPose,
        right: FootPose,
        support: str | None,
        zmp: np.ndarray,
    ) -> tuple[np.ndarray, IKResult]:
        """Servo targets (n_joints,) and the IK's result for the whole robot's CoM ``com`` (2,) moving at
        ``com_velocity`` (2,), the feet at ``left``/``right``, ``support`` the only foot on the ground (None in a
        double support) and ``zmp`` (2,) the whole robot's planned ZMP (where the servo feedforward puts the
        ground force)."""
        cx, cy = com[:2].tolist() if isinstance(com, np.ndarray) else (float(com[0]), float(com[1]))
        lead = self.config.com_feedforward
        if lead:  # the CoM led along its velocity (the same operations on floats)
            vx, vy = np.asarray(com_velocity, dtype=float).tolist()
            cx, cy = cx + lead * vx, cy + lead * vy
        target = np.array([cx, cy, self.com_height])
        goal = make(
            IKTarget, {**_NO_TORSO, "com": target, "left_sole": self._sole(left), "right_sole": self._sole(right)}
        )
        result = self.ik.solve(goal)
        self.last = result
        q = self.servo.targets(result, support, zmp, com)
        return q, result
