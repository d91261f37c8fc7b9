"""The servo targets of a control tick from the IK's joint targets: the last stage of the walker's tick.

    q = q_ik + lag_gain (q_ik - q_ik_previous) / dt + share * tau / kp

The velocity feedforward ``lag_gain`` (q_ik - q_ik_previous) / dt makes up for a position servo's steady lag
kv / kp behind a moving target (:meth:`RobotSetup.servo_lags`, ``WalkerConfig.velocity_feedforward``); it starts
on the second tick. The compliance feedforward ``share`` tau / kp makes up for the servos' sag under the load
tau that holds the IK's configuration against gravity and the LIPM's ground force
(:class:`~walker.control.compliance.ComplianceFeedforward`, ``WalkerConfig.servo_feedforward``).

Two backends, the same numbers bit for bit: the numpy code here (the reference), and with the native IK the
compiled stage of native/servo.hpp, one call on the IK kernel's kinematics of its solution.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from walker.control.compliance import ComplianceFeedforward

_SUPPORT_CODES = {None: 0, "left": 1, "right": 2}  # native/servo.hpp's support codes


class ServoTargets:
    """Servo targets from IK solutions, tick after tick (module docstring).

    Args:
        dt: [s] control period.
        lag_gain: [s] (n_joints,) velocity feedforward gain per joint, or None for none.
        compliance: the compliance feedforward, or None for none.
        share: [-] share of the compliance feedforward.
        gravity, com_height: [m/s^2], [m] the LIPM's (its ground force).
        native: the compiled stage (needs ``compliance``; the IK kernel passed to :meth:`targets` as ``placed``).
    """

    def __init__(
        self,
        dt: float,
        lag_gain: np.ndarray | None,
        compliance: ComplianceFeedforward | None,
        share: float,
        gravity: float,
        com_height: float,
        native: bool = False,
    ) -> None:
        self.dt, self.share, self.gravity, self.com_height = float(dt), float(share), float(gravity), float(com_height)
        self.lag_gain = None if lag_gain is None else np.asarray(lag_gain, dtype=float)
        self.compliance = compliance
        self._previous: np.ndarray | None = None  # the last tick's IK joint targets (the velocity term's)
        self._kernel: Any = None
        if native and compliance is not None:
            args = (self.lag_gain, self.dt, self.share, self.gravity, self.com_height)
            self._kernel = compliance.native_servo_targets(*args)

    def targets(
        self, q: np.ndarray, q_ik: np.ndarray, support: str | None, zmp: np.ndarray, com: np.ndarray, placed: Any
    ) -> np.ndarray:
        """The servo targets (n_joints,) of an IK solution: ``q`` its configuration, ``q_ik`` its joint targets;
        ``support`` the only foot on the ground (None: double support), ``zmp`` and ``com`` (2,) the LIPM's ZMP
        and CoM; ``placed`` the kinematics of ``q`` at hand (``ComplianceFeedforward.generalized``'s: the robot's
        Pinocchio data or the native IK kernel right after the IK solved for ``q``)."""
        previous = self._previous
        if self.lag_gain is not None:
            self._previous = q_ik.copy()
        if self._kernel is not None and placed is not None and not isinstance(placed, pin.Data):
            return self._kernel.targets(placed, q_ik, previous, _SUPPORT_CODES[support], zmp, com)
        q_target = q_ik
        if self.lag_gain is not None and previous is not None:
            rate = (q_ik - previous) / self.dt
            q_target = q_target + self.lag_gain * rate
        if self.compliance is not None:
            tau = self.compliance.torques(q, support, zmp, com, self.gravity, self.com_height, placed=placed)
            q_target = q_target + self.share * self.compliance.offsets(tau)
        return q_target
