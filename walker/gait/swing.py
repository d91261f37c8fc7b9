"""Swing-foot trajectories: lift-off to touch-down with the sole parallel to the ground.

The swing foot's pose is (x, y, z, yaw); roll and pitch stay zero throughout, so the sole is parallel to the
(flat) ground at every instant, including an early touch-down. With the phase s = (t - t0) / (t1 - t0):

    p(t) = p0 + (p1 - p0) sigma(s) + e_z h b(s)
    sigma(s) = 10 s^3 - 15 s^4 + 6 s^5          (minimum-jerk: sigma(0) = 0, sigma(1) = 1)
    b(s)     = 64 s^3 (1 - s)^3                  (bump: b(0) = b(1) = 0, b(1/2) = 1, 0 <= b <= 1)

Both sigma and b have zero first and second derivatives at s = 0 and s = 1, so the foot leaves and reaches the
ground with zero velocity and zero acceleration, and on flat ground (z0 = z1) its height stays in [z0, z0 + h]
with the apex h at mid-swing. Yaw moves the short way round (p1 - p0 is wrapped to [-pi, pi)).

**Retargeting** (a lunge moves the footstep mid-swing): at time t_r the target changes by d; the trajectory
gains the correction d sigma((t - t_r) / (t1 - t_r)) for t >= t_r. The correction and its first two
derivatives are zero at t_r, so position, velocity and acceleration are continuous there, and it is complete,
at rest, at t1. Retargets compose (their corrections add up).

**Early touch-down** (section 4 of the paper: "the algorithm must not move the swinging foot any further when
it accidentally hits the ground [...] the swinging foot must also be in parallel to the ground at that
moment"): told the foot touched the ground at t_c, the trajectory holds the pose it had at t_c, sole parallel,
zero velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from walker.errors import ConfigError, check_finite, check_range
from walker.frozen import make
from walker.gait.footsteps import Footstep


@dataclass(frozen=True)
class FootPose:
    """A sole pose parallel to the ground: position of the sole frame and yaw, world frame."""

    x: float  # [m]
    y: float  # [m]
    z: float = 0.0  # [m]
    yaw: float = 0.0  # [rad]

    def __post_init__(self) -> None:
        try:  # plain floats first: feet trajectories build several poses per control tick
            ok = math.isfinite(self.x) and math.isfinite(self.y) and math.isfinite(self.z) and math.isfinite(self.yaw)
        except TypeError:
            ok = False
        if not ok:
            check_finite("FootPose", (self.x, self.y, self.z, self.yaw))

    @classmethod
    def _finite(cls, x: float, y: float, z: float, yaw: float) -> FootPose:
        """``FootPose(x, y, z, yaw)`` for values the caller knows finite, without the dataclass ``__init__``.

        A swing builds a new pose every control tick, and the frozen ``__init__`` (an ``object.__setattr__`` per
        field, then ``__post_init__``) costs more than the swing's arithmetic. The pose is the same: the fields land
        in the instance ``__dict__`` in field order, as ``__init__`` puts them (:func:`walker.frozen.make`), so
        equality, hash, repr, pickling and the frozen ``__setattr__`` are those of ``FootPose(x, y, z, yaw)``. Only
        the finiteness check is skipped: the caller must have made it (see :meth:`SwingTrajectory.pose`). (Its
        attributes read from that materialised dict, some 10-20 ns slower each than from the inline values
        ``__init__`` leaves; setting them through ``object.__setattr__`` instead costs more than the few reads per
        tick save.)
        """
        return make(cls, {"x": x, "y": y, "z": z, "yaw": yaw})

    @classmethod
    def of(cls, footstep: Footstep, z: float = 0.0) -> FootPose:
        return cls(footstep.x, footstep.y, z, footstep.yaw)

    @classmethod
    def from_array(cls, a: np.ndarray) -> FootPose:
        return cls(float(a[0]), float(a[1]), float(a[2]), float(a[3]))

    def array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z, self.yaw])


@dataclass(frozen=True)
class SwingState:
    """Swing-foot pose and its first two time derivatives, each (x, y, z, yaw)."""

    pose: FootPose
    velocity: np.ndarray  # [m/s, m/s, m/s, rad/s]
    acceleration: np.ndarray  # [m/s^2, ..., rad/s^2]


def min_jerk(s: float) -> tuple[float, float, float]:
    """sigma(s) = 10 s^3 - 15 s^4 + 6 s^5 and its first two derivatives in s, clamped outside [0, 1]."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (
        s**3 * (10.0 - 15.0 * s + 6.0 * s * s),
        30.0 * s * s * (1.0 - s) ** 2,
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
    )


def bump(s: float) -> tuple[float, float, float]:
    """b(s) = 64 s^3 (1 - s)^3 and its first two derivatives in s, zero outside [0, 1]."""
    if s <= 0.0 or s >= 1.0:
        return 0.0, 0.0, 0.0
    u = 1.0 - s
    return (
        64.0 * s**3 * u**3,
        192.0 * s * s * u * u * (u - s),
        384.0 * s * u * (u * u - 3.0 * s * u + s * s),
    )


def _wrap(angle: float) -> float:
    """``angle`` wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _delta(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """b - a with the yaw difference wrapped to [-pi, pi)."""
    d = b - a
    d[3] = _wrap(float(d[3]))
    return d


_Pose4 = tuple[float, float, float, float]  # (x, y, z, yaw)
_Terms = tuple[float, float, _Pose4, _Pose4, float, tuple[tuple[float, float, list[float]], ...]]


@dataclass(frozen=True)
class _Correction:
    t_from: float  # [s]
    delta: np.ndarray  # (4,) target change


@dataclass(frozen=True)
class SwingTrajectory:
    """A swing from ``start`` (lift-off at ``t_liftoff``) to ``target`` (touch-down at ``t_touchdown``).

    Immutable: :meth:`retargeted` and :meth:`touched_down` return new trajectories.
    """

    start: FootPose
    target: FootPose
    t_liftoff: float  # [s]
    t_touchdown: float  # [s]
    height: float = 0.02  # [m] apex above the lift-off/touch-down line at mid-swing
    corrections: tuple[_Correction, ...] = field(default=(), repr=False)
    t_contact: float | None = None  # [s] early touch-down, if any
    _target0: FootPose | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        check_finite("SwingTrajectory.t_liftoff", self.t_liftoff)
        check_range("SwingTrajectory.t_touchdown", self.t_touchdown, self.t_liftoff, lo_open=True, unit="s")
        check_range("SwingTrajectory.height", self.height, 0.0, unit="m")
        if self._target0 is None:
            object.__setattr__(self, "_target0", self.target)

    @property
    def duration(self) -> float:
        return self.t_touchdown - self.t_liftoff

    @property
    def landed(self) -> bool:
        """True once an early touch-down was reported."""
        return self.t_contact is not None

    def _nominal(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pos, vel, acc = self._evaluate(t, derivatives=True)
        return np.array(pos), np.array(vel), np.array(acc)

    def _evaluate(self, t: float, derivatives: bool) -> tuple[list[float], list[float], list[float]]:
        """Position (and, if asked, velocity and acceleration) of the module docstring's p(t), as float lists.

        Plain floats: the same IEEE operations, in the same order, as elementwise numpy on 4-vectors, at a
        fraction of the cost for four numbers.
        """
        T = self.duration
        s = (t - self.t_liftoff) / T
        p0 = self.start
        p1 = self._target0 or self.target
        d = [p1.x - p0.x, p1.y - p0.y, p1.z - p0.z, _wrap(p1.yaw - p0.yaw)]
        sg, dsg, ddsg = min_jerk(s)
        b, db, ddb = bump(s)
        pos = [p0.x + d[0] * sg, p0.y + d[1] * sg, p0.z + d[2] * sg, p0.yaw + d[3] * sg]
        pos[2] += self.height * b
        vel: list[float] = []
        acc: list[float] = []
        if derivatives:
            T2 = T * T
            vel = [di * dsg / T for di in d]
            acc = [di * ddsg / T2 for di in d]
            vel[2] += self.height * db / T
            acc[2] += self.height * ddb / T2
        for c in self.corrections:
            Tc = self.t_touchdown - c.t_from
            sg, dsg, ddsg = min_jerk((t - c.t_from) / Tc)
            delta = c.delta.tolist()
            pos = [p + di * sg for p, di in zip(pos, delta, strict=True)]
            if derivatives:
                Tc2 = Tc * Tc
                vel = [v + di * dsg / Tc for v, di in zip(vel, delta, strict=True)]
                acc = [a + di * ddsg / Tc2 for a, di in zip(acc, delta, strict=True)]
        return pos, vel, acc

    @cached_property
    def _position_terms(
        self,
    ) -> tuple[float, float, _Pose4, _Pose4, float, tuple[tuple[float, float, list[float]], ...]]:
        """What :meth:`_position` needs besides ``t``: (t_liftoff, duration, p0, p1 - p0 with the yaw wrapped,
        height, and per correction (t_from, t_touchdown - t_from, delta as floats)).

        None of it depends on ``t`` and the trajectory is immutable (retargets and touch-downs make new ones, whose
        caches start empty), so it is computed on the first call instead of at every control tick. The values are
        those :meth:`_evaluate` computes per call, by the same operations.
        """
        p0 = self.start
        p1 = self._target0 or self.target
        d = (p1.x - p0.x, p1.y - p0.y, p1.z - p0.z, _wrap(p1.yaw - p0.yaw))
        corrections = tuple((c.t_from, self.t_touchdown - c.t_from, c.delta.tolist()) for c in self.corrections)
        return self.t_liftoff, self.duration, (p0.x, p0.y, p0.z, p0.yaw), d, self.height, corrections

    def _position(self, t: float) -> _Pose4:
        """``_evaluate(t, derivatives=False)[0]``, bit for bit, as a tuple: the per-tick path of :meth:`pose`.

        The same IEEE operations in the same order, with the t-independent terms cached (:attr:`_position_terms`)
        and only the values of sigma and b (:func:`min_jerk`, :func:`bump`, inlined: same expressions, same
        clamping; a nan ``s`` reaches the polynomials in both).
        """
        t0, T, (x, y, z, yaw), (dx, dy, dz, dyaw), height, corrections = self._position_terms
        s = (t - t0) / T
        if s <= 0.0:
            sg = b = 0.0
        elif s >= 1.0:
            sg, b = 1.0, 0.0
        else:
            u = 1.0 - s
            sg = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
            b = 64.0 * s**3 * u**3
        x, y, z, yaw = x + dx * sg, y + dy * sg, z + dz * sg, yaw + dyaw * sg
        z += height * b
        for t_from, Tc, delta in corrections:
            s = (t - t_from) / Tc
            sg = 0.0 if s <= 0.0 else 1.0 if s >= 1.0 else s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
            x, y, z, yaw = x + delta[0] * sg, y + delta[1] * sg, z + delta[2] * sg, yaw + delta[3] * sg
        return x, y, z, yaw

    def state(self, t: float) -> SwingState:
        """Pose, velocity and acceleration at ``t`` (start before lift-off, target after touch-down)."""
        if self.t_contact is not None and t >= self.t_contact:
            pos, _, _ = self._evaluate(self.t_contact, derivatives=False)
            return SwingState(FootPose(*pos), np.zeros(4), np.zeros(4))
        pos, vel, acc = self._evaluate(t, derivatives=True)
        return SwingState(FootPose(*pos), np.array(vel), np.array(acc))

    def pose(self, t: float) -> FootPose:
        """The pose of :meth:`state` (without its derivatives)."""
        if self.t_contact is not None and t >= self.t_contact:
            t = self.t_contact
        x, y, z, yaw = self._position(t)
        # A sum of floats is finite only if every term is (an inf or nan term makes it inf or nan; an overflow of
        # finite terms only sends a valid pose the checked way): one test admits exactly the finite poses to the
        # unchecked construction, and anything else (a nan t) gets FootPose's own error.
        if math.isfinite(x + y + z + yaw):
            return FootPose._finite(x, y, z, yaw)
        return FootPose(x, y, z, yaw)

    def is_descending(self, t: float) -> bool:
        """True in the second half of the swing, where a ground contact is an early touch-down."""
        return not self.landed and self.t_liftoff + 0.5 * self.duration <= t < self.t_touchdown

    def retargeted(self, t: float, target: FootPose) -> SwingTrajectory:
        """This swing with its touch-down pose changed to ``target`` from time ``t`` on (C2-continuous at
        ``t``).

        Raises:
            ConfigError: if the foot has already touched down, or ``t`` is not before the touch-down time.
        """
        if self.landed:
            raise ConfigError(f"cannot retarget a swing that touched down early at t = {self.t_contact:g} s")
        if not t < self.t_touchdown:
            raise ConfigError(f"retarget time t = {t:g} s must be before the touch-down at {self.t_touchdown:g} s")
        t_from = max(float(t), self.t_liftoff)
        c = _Correction(t_from, _delta(self.target.array(), target.array()))
        return replace(self, target=target, corrections=(*self.corrections, c))

    def touched_down(self, t: float) -> SwingTrajectory:
        """This swing stopped at its pose at ``t`` (clamped to the swing): no further descent, sole flat.

        A second report keeps the first contact time.
        """
        if self.landed:
            return self
        check_finite("touch-down time", t)
        return replace(self, t_contact=min(max(float(t), self.t_liftoff), self.t_touchdown))

    @cached_property
    def landing_pose(self) -> FootPose:
        """Where the foot ends up: the contact pose after an early touch-down, else the target."""
        if self.t_contact is not None:
            return self.pose(self.t_contact)
        return self.target
