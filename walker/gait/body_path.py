"""The body path: the planar pose (x, y, yaw) a walking command would move the robot along.

The body moves with a piecewise-constant twist (v_x, v_y, omega) given in its own frame. Over a segment of
length tau starting at pose (x0, y0, theta0) the motion is integrated exactly:

    theta(tau) = theta0 + omega tau
    [x, y](tau) = [x0, y0] + R(theta0) tau [S(a) v_x - C(a) v_y,  C(a) v_x + S(a) v_y],   a = omega tau

with S(a) = sin(a)/a and C(a) = (1 - cos a)/a (both finite as a -> 0, so straight walking is the omega = 0
limit, not a special case). The footstep planner samples this path to place the feet.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from walker.errors import ConfigError, check_finite


def _sinc(a: float) -> float:
    return float(np.sinc(a / math.pi))


def integrate_twist(pose: Sequence[float] | np.ndarray, v_x: float, v_y: float, omega: float, tau: float) -> np.ndarray:
    """Pose after moving ``tau`` seconds from ``pose`` = (x, y, yaw) with the body-frame twist (v_x, v_y,
    omega)."""
    x0, y0, th0 = (float(p) for p in pose)
    a = omega * tau
    s = _sinc(a)
    c = math.sin(0.5 * a) * _sinc(0.5 * a)  # (1 - cos a) / a
    dx_b = tau * (s * v_x - c * v_y)
    dy_b = tau * (c * v_x + s * v_y)
    ct, st = math.cos(th0), math.sin(th0)
    return np.array([x0 + ct * dx_b - st * dy_b, y0 + st * dx_b + ct * dy_b, th0 + a])


@dataclass(frozen=True)
class Twist:
    """A body-frame twist held from ``t`` on."""

    t: float  # [s]
    v_x: float  # [m/s]
    v_y: float  # [m/s]
    omega: float  # [rad/s]


class BodyPath:
    """Pose of the body under a piecewise-constant twist; the body stands still before the first knot.

    Args:
        start: (x, y, yaw) at and before ``knots[0].t``.
        knots: twists in increasing time; each holds until the next one, the last one forever (end with a zero
            twist to stop).
    """

    def __init__(self, start: Sequence[float], knots: Sequence[Twist]) -> None:
        check_finite("BodyPath.start", start)
        if len(start) != 3:
            raise ConfigError(f"BodyPath.start must be (x, y, yaw), got {len(start)} values")
        if not knots:
            raise ConfigError("BodyPath needs at least one twist knot")
        times = [k.t for k in knots]
        if any(b < a for a, b in itertools.pairwise(times)):
            raise ConfigError(f"BodyPath knots must be in increasing time, got {times}")
        self.knots = tuple(knots)
        self._times = times
        poses = [np.asarray(start, dtype=float)]
        for a, b in itertools.pairwise(knots):
            poses.append(integrate_twist(poses[-1], a.v_x, a.v_y, a.omega, b.t - a.t))
        self._poses = poses

    def pose_at(self, t: float) -> np.ndarray:
        """(x, y, yaw) of the body at time ``t`` (world frame; yaw is not wrapped, it counts full turns)."""
        if t <= self._times[0]:
            return self._poses[0].copy()
        i = bisect.bisect_right(self._times, t) - 1
        k = self.knots[i]
        return integrate_twist(self._poses[i], k.v_x, k.v_y, k.omega, t - k.t)

    def twist_at(self, t: float) -> Twist:
        """The twist held at time ``t`` (zero before the first knot)."""
        if t < self._times[0]:
            return Twist(t, 0.0, 0.0, 0.0)
        return self.knots[bisect.bisect_right(self._times, t) - 1]
