"""The small interface between a simulator (or a robot) and the walker.

A simulator fills a :class:`SensorRecord` every control tick and applies the :class:`JointCommand` it gets back.
Nothing here knows about MuJoCo, so the same walker can drive another simulator or a real Nao.

Conventions: world frame x forward, y left, z up; quaternions (w, x, y, z); joints in the order of
``joint_names``; FSR values in newtons in the order FL, FR, RL, RR (front/rear, left/right of each foot).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from walker.frozen import frozen_result, make

FSR_ORDER: tuple[str, str, str, str] = ("FL", "FR", "RL", "RR")


@frozen_result  # built by new_sensor_record
@dataclass(frozen=True)
class SensorRecord:
    """What the robot's sensors read at time ``t`` (possibly delayed and noisy)."""

    t: float  # [s]
    joint_names: tuple[str, ...]
    q: np.ndarray  # [rad] joint encoder angles, (n,)
    dq: np.ndarray  # [rad/s] joint velocities, (n,)
    imu_quat: np.ndarray  # (4,) torso orientation in the world, (w, x, y, z)
    imu_gyro: np.ndarray  # [rad/s] (3,) angular velocity in the IMU frame
    imu_acc: np.ndarray  # [m/s^2] (3,) specific force in the IMU frame
    fsr_left: np.ndarray  # [N] (4,) left-foot FSRs, FSR_ORDER
    fsr_right: np.ndarray  # [N] (4,) right-foot FSRs, FSR_ORDER


def new_sensor_record(
    t: float,
    joint_names: tuple[str, ...],
    q: np.ndarray,
    dq: np.ndarray,
    imu_quat: np.ndarray,
    imu_gyro: np.ndarray,
    imu_acc: np.ndarray,
    fsr_left: np.ndarray,
    fsr_right: np.ndarray,
) -> SensorRecord:
    """``SensorRecord(t, joint_names, ...)``, the same record in half the time, for callers that make one every
    control tick: the frozen dataclass's ``__init__`` stores each field with its own ``object.__setattr__`` call;
    this sets the instance dictionary (the fields in their order) in one (:func:`walker.frozen.make`; SensorRecord
    is checked to have no ``__post_init__`` it would skip, and tests/sim/test_sim_layer.py that both records are
    equal)."""
    return make(
        SensorRecord,
        {
            "t": t,
            "joint_names": joint_names,
            "q": q,
            "dq": dq,
            "imu_quat": imu_quat,
            "imu_gyro": imu_gyro,
            "imu_acc": imu_acc,
            "fsr_left": fsr_left,
            "fsr_right": fsr_right,
        },
    )


@dataclass(frozen=True)
class JointCommand:
    """Servo position targets for the named joints."""

    joint_names: tuple[str, ...]
    q_target: np.ndarray  # [rad] (n,)
    info: dict[str, float] = field(default_factory=dict)  # controller signals worth logging (zmp_ref_x, ...)


class Controller(Protocol):
    """Anything that turns a sensor record into servo targets, once per control tick (the walker's
    :class:`walker.control.WalkingController`; a plant or simulator loop needs nothing else of it)."""

    def step(self, record: SensorRecord) -> JointCommand: ...
