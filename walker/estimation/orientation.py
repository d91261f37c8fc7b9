"""The torso orientation from the IMU: a complementary filter of its orientation and its gyro.

The IMU reports an orientation (the Nao's inertial board fuses its accelerometer and gyro into roll and pitch;
the simulated one adds a small random rotation per record, ``sensors.orientation_noise``) and an angular rate.
The orientation enters the CoM estimate times the CoM height above the support sole: tilt noise becomes CoM
noise, which the observers pass on to the preview controller's CoM target and so to the ZMP (docs/walking.md).

:class:`OrientationFilter` integrates the gyro between records and pulls the result towards the reported
orientation with time constant ``tau``: per record, with ``dt`` since the last one,

    q <- q * exp(dt * (w_prev + w) / 2)          (body-frame rate, the mean of the two records)
    q <- q * exp(alpha * log(q^-1 * q_imu))      alpha = dt / (tau + dt)

so the reported orientation's noise is averaged over about ``tau`` while the gyro carries the fast motion
without lag. During the first ``(tau + dt) / dt`` records alpha is ``1 / n`` instead (the n-th record): the
estimate starts as the running mean of the reports rather than trusting the first one alone. A gyro bias b
would leave a steady error of about b * tau (the simulated gyro has none). ``tau = 0`` passes the reported
orientation through unchanged.

Quaternions are (w, x, y, z), the orientation of the IMU frame in the world (MuJoCo's ``framequat``), and the
rate is in the IMU frame (MuJoCo's ``gyro``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from walker.errors import ConfigError, SimulationError, check_range
from walker.model.joint_map import quat_product


def _exp(x: float, y: float, z: float) -> tuple[float, float, float, float]:
    """The unit quaternion of the rotation vector (x, y, z)."""
    angle = math.sqrt(x * x + y * y + z * z)
    if angle == 0.0:
        return (1.0, 0.0, 0.0, 0.0)
    s = math.sin(angle / 2) / angle
    return (math.cos(angle / 2), s * x, s * y, s * z)


def _log(q: Sequence[float]) -> tuple[float, float, float]:
    """The rotation vector of the unit quaternion ``q``, the shorter way round (angle <= pi)."""
    w, x, y, z = q
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    if s == 0.0:
        return (0.0, 0.0, 0.0)
    k = 2.0 * math.atan2(s, w) / s
    return (k * x, k * y, k * z)


class OrientationFilter:
    """Complementary filter of an IMU's orientation and rate (module docstring).

    Args:
        time_constant: [s] ``tau``, how long the reported orientation is averaged; 0 passes it through.
        name: the setting's name in error messages.
    """

    def __init__(self, time_constant: float, name: str = "time_constant") -> None:
        check_range(name, time_constant, 0.0, 10.0, unit="s")
        self.tau = float(time_constant)
        self.name = name
        self.reset()

    def reset(self) -> None:
        """Forget the estimate: the next record starts it anew."""
        self._q: tuple[float, float, float, float] | None = None
        self._t = 0.0
        self._rate = (0.0, 0.0, 0.0)
        self._n = 0

    def update(self, t: float, quat: np.ndarray, gyro: np.ndarray) -> np.ndarray:
        """The filtered orientation at time ``t`` [s] from the reported ``quat`` (4,) and ``gyro`` (3,) [rad/s].

        A record no later than the last one restarts the filter (a simulator reset); one at the same time
        returns the current estimate unchanged.
        """
        if self.tau == 0.0:
            return quat
        try:
            qw, qx, qy, qz = _floats(quat)
            gx, gy, gz = _floats(gyro)
        except ValueError:
            raise imu_shape_error(t, quat, gyro) from None
        rate = (gx, gy, gz)
        norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        if not (math.isfinite(norm) and norm > 0.0 and math.isfinite(gx) and math.isfinite(gy) and math.isfinite(gz)):
            raise imu_value_error(t, quat, gyro)
        measured = (qw / norm, qx / norm, qy / norm, qz / norm)
        if self._q is not None and t == self._t:
            return np.array(self._q)
        if self._q is None or t < self._t:
            self._q, self._t, self._rate, self._n = measured, t, rate, 1
            return np.array(measured)
        dt = t - self._t
        self._n += 1
        half = 0.5 * dt
        r0, r1, r2 = self._rate
        q = quat_product(self._q, _exp(half * (r0 + gx), half * (r1 + gy), half * (r2 + gz)))
        alpha = max(dt / (self.tau + dt), 1.0 / self._n)
        ex, ey, ez = _log(quat_product((q[0], -q[1], -q[2], -q[3]), measured))
        w, x, y, z = quat_product(q, _exp(alpha * ex, alpha * ey, alpha * ez))
        norm = math.sqrt(w * w + x * x + y * y + z * z)
        self._q = (w / norm, x / norm, y / norm, z / norm)
        self._t, self._rate = t, rate
        return np.array(self._q)


def imu_value_error(
    t: float, quat: np.ndarray | Sequence[float], gyro: np.ndarray | Sequence[float]
) -> SimulationError:
    """The error for an IMU record whose orientation or rate is not finite, or whose quaternion is zero."""
    return SimulationError(
        f"IMU record at t = {t!r} s: the orientation {np.asarray(quat).tolist()} and the rate "
        f"{np.asarray(gyro).tolist()} must be finite, with a non-zero quaternion"
    )


def imu_shape_error(t: float, quat: np.ndarray | Sequence[float], gyro: np.ndarray | Sequence[float]) -> ConfigError:
    """The error for an IMU record whose orientation is not 4 numbers or whose rate is not 3."""
    return ConfigError(
        f"IMU record at t = {t!r} s: the orientation must be 4 numbers (w, x, y, z) and the rate 3 (x, y, z); "
        f"got shapes {np.shape(quat)} and {np.shape(gyro)}"
    )


def _floats(v: np.ndarray | Sequence[float]) -> list[float]:
    """The entries of ``v`` as Python floats (``tolist`` for an array: the same values, fewer calls)."""
    return v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]
