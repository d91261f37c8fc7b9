"""What the robot's sensors add to the truth: delay, noise, quantisation (simulator side, numpy only).

On the Nao the sensor values reach the walking engine about three control frames late (30 ms at 100 Hz); the
encoders resolve 0.1 deg; FSRs are noisy at the 0.1 N level. :class:`SensorModel` holds those numbers and
:class:`DelayedNoisySensors` applies them to exact :class:`~walker.interfaces.SensorRecord` values, deterministically
for a seed.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from walker.errors import ConfigError, check_range
from walker.interfaces import SensorRecord, new_sensor_record
from walker.model.joint_map import quat_product


@dataclass(frozen=True)
class SensorModel:
    """Delay and noise of the simulated sensors. All noise is zero-mean Gaussian, seeded per run."""

    delay_frames: int = 3  # [control frames] age of the data the controller sees (Nao: 3 frames)
    joint_noise: float = 0.0  # [rad] std of the encoder noise
    joint_resolution: float = np.deg2rad(0.1)  # [rad] encoder quantisation step (0 = none)
    gyro_noise: float = 0.005  # [rad/s] std
    acc_noise: float = 0.02  # [m/s^2] std
    orientation_noise: float = 0.002  # [rad] std of a small random rotation applied to the IMU orientation
    fsr_noise: float = 0.05  # [N] std per FSR; readings are clipped at 0

    def __post_init__(self) -> None:
        if isinstance(self.delay_frames, bool) or not isinstance(self.delay_frames, int | np.integer):
            raise ConfigError(f"sensors.delay_frames = {self.delay_frames!r} must be an integer in [0, 50] frames")
        check_range("sensors.delay_frames", self.delay_frames, 0, 50, unit="frames")
        for name in ("joint_noise", "joint_resolution", "gyro_noise", "acc_noise", "orientation_noise", "fsr_noise"):
            check_range(f"sensors.{name}", getattr(self, name), 0.0, 1.0)

    @classmethod
    def ideal(cls, delay_frames: int = 0) -> SensorModel:
        """Exact sensors, optionally delayed."""
        return cls(
            delay_frames=delay_frames,
            joint_noise=0.0,
            joint_resolution=0.0,
            gyro_noise=0.0,
            acc_noise=0.0,
            orientation_noise=0.0,
            fsr_noise=0.0,
        )


def _rotation_quat(v: np.ndarray) -> np.ndarray:
    """The unit quaternion of the rotation vector ``v``."""
    angle = math.sqrt(float(v.dot(v)))  # what np.linalg.norm computes for a vector
    if angle == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    half = angle / 2
    out = np.empty(4)
    out[0] = np.cos(half)
    out[1:] = np.sin(half) * (v / angle)
    return out


def _rotated(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``quat_mul(quat, _rotation_quat(v))`` with the rotation's entries as floats (the same operations)."""
    angle = math.sqrt(float(v.dot(v)))
    if angle == 0.0:
        return quat_mul(quat, _rotation_quat(v))
    half = angle / 2
    c, s = float(np.cos(half)), float(np.sin(half))
    x, y, z = v.tolist()
    return quat_mul(quat, (c, s * (x / angle), s * (y / angle), s * (z / angle)))


def quat_mul(a: np.ndarray | Sequence[float], b: np.ndarray | Sequence[float]) -> np.ndarray:
    """Hamilton product of (w, x, y, z) quaternions (:func:`walker.model.joint_map.quat_product` on arrays)."""
    return np.array(
        quat_product(a.tolist() if isinstance(a, np.ndarray) else a, b.tolist() if isinstance(b, np.ndarray) else b)
    )


class DelayedNoisySensors:
    """Applies a :class:`SensorModel` to a stream of exact records, one per control frame.

    ``push(exact)`` returns the record the controller sees at this frame: the noisy version of the record from
    ``delay_frames`` frames ago (the oldest one available during the first frames). Each record takes the next
    noise values of the seeded stream when it enters the buffer (drawn ahead, see :meth:`_noise`), so the sequence
    depends only on the seed and the records.
    """

    def __init__(self, model: SensorModel, seed: int) -> None:
        self.model = model
        self._rng = np.random.default_rng(seed)
        self._buffer: collections.deque[SensorRecord] = collections.deque(maxlen=int(model.delay_frames) + 1)
        self._scales = np.zeros(0)  # per-draw standard deviations, built on the first record
        self._n_joints = -1
        # the noise of the coming records, drawn ahead (_noise): the variates as drawn, the same scaled (one row
        # per record), and the row of the next record
        self._raw = self._rows = np.zeros((0, 0))
        self._next = 0

    def push(self, exact: SensorRecord) -> SensorRecord:
        self._buffer.append(self._corrupt(exact))
        return self._buffer[0]

    def _draw_scales(self, n_joints: int) -> np.ndarray:
        """The standard deviation of every number :meth:`_corrupt` draws, in the order it uses them:
        encoders (if noisy), orientation (if noisy), gyro, accelerometer, left and right FSRs."""
        m = self.model
        parts = []
        if m.joint_noise:
            parts.append(np.full(n_joints, m.joint_noise))
        if m.orientation_noise:
            parts.append(np.full(3, m.orientation_noise))
        parts += [np.full(3, m.gyro_noise), np.full(3, m.acc_noise), np.full(8, m.fsr_noise)]
        return np.concatenate(parts)

    def _noise(self, n_joints: int) -> np.ndarray:
        """The noise of one record with ``n_joints`` encoders, in :meth:`_draw_scales` order.

        One draw for the whole record: Generator.normal(0, s) is 0 + s z with z its standard normal variates, so
        scaling one call's variates gives the very numbers of one normal() call per field. And one draw for
        :data:`_AHEAD` records: the generator fills an array one variate after the other from its state and keeps
        nothing between calls, so one call's variates are those of consecutive calls, in order; a record whose
        draw needs another length (another joint count) starts where the last one stopped (the unused variates
        first)."""
        if n_joints != self._n_joints or self._next == len(self._rows):
            if n_joints != self._n_joints:
                self._scales, self._n_joints = self._draw_scales(n_joints), n_joints
            k = len(self._scales)
            unused = self._raw[self._next :].ravel()
            records = max(_AHEAD, -(-len(unused) // k))
            raw = np.concatenate((unused, self._rng.standard_normal(records * k - len(unused)))).reshape(records, k)
            self._raw, self._rows, self._next = raw, raw * self._scales, 0
            self._rows += 0.0  # the 0 + s z of normal(0, s) (it turns a -0.0 into 0.0)
        row = self._rows[self._next]
        self._next += 1
        return row

    def _corrupt(self, r: SensorRecord) -> SensorRecord:
        m = self.model
        n = len(r.q)
        noise = self._noise(n)
        i = 0
        if m.joint_noise:
            q = r.q + noise[:n]
            i = n
        else:
            q = r.q if m.joint_resolution else r.q.copy()  # quantising makes a new array anyway
        if m.joint_resolution:
            q = np.rint(q / m.joint_resolution)  # np.round with no decimals
            q *= m.joint_resolution
        quat = r.imu_quat
        if m.orientation_noise:
            quat = _rotated(quat, noise[i : i + 3])
            i += 3
        # The gyro, accelerometer and FSRs, whose noise is the rest of the draw, in one new array: one addition
        # and one clip for all 14 (each entry's own operations: a clip at -inf leaves the gyro and accelerometer
        # as they are, NaN included), and the record's fields views of it.
        rest = np.concatenate((r.imu_gyro, r.imu_acc, r.fsr_left, r.fsr_right))
        rest += noise[i:]
        np.maximum(rest, _REST_FLOOR, out=rest)
        return new_sensor_record(r.t, r.joint_names, q, r.dq, quat, rest[:3], rest[3:6], rest[6:10], rest[10:])


_AHEAD = 100  # records whose noise DelayedNoisySensors draws at once (1 s of control frames at 100 Hz)

# what the readings after the orientation are clipped at: gyro and accelerometer not at all, the FSRs at 0 N
_REST_FLOOR = np.array([-np.inf] * 6 + [0.0] * 8)
