"""Divergent component of motion (DCM) of a footstep plan, and exact LIPM propagation.

Per horizontal plane the LIPM is ``c'' = omega^2 (c - p)`` with ``omega = sqrt(g / z_c)``, CoM ``c`` and
ZMP ``p``. With the DCM ``xi = c + c'/omega`` it splits into a stable and an unstable first-order part::

    c'  = omega (xi - c)          (converges to xi)
    xi' = omega (xi - p)          (diverges from p)

The only DCM trajectory that stays bounded for a given future ZMP is
``xi(t) = omega * integral_t^inf exp(-omega (s - t)) p(s) ds``: the DCM reference of a plan.

Reference ZMP of a plan (the convention of :mod:`walker.gait.footsteps`): during the double support of
footstep ``i >= 1`` the ZMP moves linearly from footstep ``i - 1`` to footstep ``i``, then rests on
footstep ``i`` until its ``t_end``; footstep 0 holds the ZMP for its whole support, and after the plan's
end the ZMP stays on the last footstep. Positions are the sole-frame origins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from walker.errors import check_range
from walker.gait.footsteps import FootstepPlan


@dataclass(frozen=True)
class ZmpSegment:
    """ZMP moving linearly from ``p0`` at ``t0`` to ``p1`` at ``t1`` (world, [m])."""

    t0: float  # [s]
    t1: float  # [s]
    p0: tuple[float, float]  # [m]
    p1: tuple[float, float]  # [m]

    @property
    def slope(self) -> np.ndarray:
        """[m/s] ZMP velocity on the segment."""
        if self.t1 <= self.t0:
            return np.zeros(2)
        return (np.asarray(self.p1) - np.asarray(self.p0)) / (self.t1 - self.t0)


def zmp_segments(plan: FootstepPlan) -> tuple[ZmpSegment, ...]:
    """The plan's reference ZMP as piecewise-linear segments covering [t_start, t_final]."""
    segs = []
    first = plan[0]
    segs.append(ZmpSegment(first.t_begin, first.t_end, (first.x, first.y), (first.x, first.y)))
    for i in range(1, len(plan)):
        prev, f = plan[i - 1], plan[i]
        if f.double_support > 0:
            segs.append(ZmpSegment(f.t_begin, f.t_single, (prev.x, prev.y), (f.x, f.y)))
        if f.t_end > f.t_single:
            segs.append(ZmpSegment(f.t_single, f.t_end, (f.x, f.y), (f.x, f.y)))
    return tuple(segs)


class DcmReference:
    """Reference ZMP and bounded DCM of one footstep plan (build once per plan, evaluate every tick).

    On a segment with ZMP ``p(t) = p_a + s (t - t_a)`` the DCM solution is
    ``xi(t) = p(t) + s/omega + (xi(t_b) - p(t_b) - s/omega) exp(-omega (t_b - t))``; starting from
    ``xi(t_final) = p_last`` (the ZMP rests there forever) this is evaluated backwards over the segments.
    """

    def __init__(self, plan: FootstepPlan, omega: float) -> None:
        self.omega = check_range("DcmReference.omega", omega, lo=0.0, lo_open=True, unit="1/s")
        self.plan = plan
        self.segments = zmp_segments(plan)
        self._t_ends = np.array([s.t1 for s in self.segments])
        xi_end = np.empty((len(self.segments), 2))
        xi = np.array(self.segments[-1].p1, dtype=float)
        for k in range(len(self.segments) - 1, -1, -1):
            xi_end[k] = xi
            seg = self.segments[k]
            xi = self._backward(seg, xi, seg.t0)
        self._xi_end = xi_end

    def _backward(self, seg: ZmpSegment, xi_b: np.ndarray, t: float) -> np.ndarray:
        s = seg.slope
        p_b = np.asarray(seg.p1, dtype=float)
        p_t = p_b - s * (seg.t1 - t)
        return p_t + s / self.omega + (xi_b - p_b - s / self.omega) * math.exp(-self.omega * (seg.t1 - t))

    def _segment(self, t: float) -> int:
        return min(int(np.searchsorted(self._t_ends, t, side="right")), len(self.segments) - 1)

    def zmp(self, t: float) -> np.ndarray:
        """[m] reference ZMP (x, y) at time ``t``."""
        if t >= self.segments[-1].t1:
            return np.array(self.segments[-1].p1, dtype=float)
        seg = self.segments[self._segment(t)]
        return np.asarray(seg.p0, dtype=float) + seg.slope * max(t - seg.t0, 0.0)

    def zmp_rate(self, t: float) -> np.ndarray:
        """[m/s] reference ZMP velocity at ``t`` (right-continuous)."""
        if t >= self.segments[-1].t1:
            return np.zeros(2)
        return self.segments[self._segment(t)].slope

    def dcm(self, t: float) -> np.ndarray:
        """[m] reference DCM (x, y) at time ``t``: the bounded solution for the plan's ZMP."""
        if t >= self.segments[-1].t1:
            return np.array(self.segments[-1].p1, dtype=float)
        k = self._segment(t)
        return self._backward(self.segments[k], self._xi_end[k], t)


def propagate(
    c: np.ndarray, v: np.ndarray, p: np.ndarray, p_rate: np.ndarray, dt: float, omega: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact LIPM step: CoM position and velocity after ``dt`` with ZMP ``p + p_rate * tau``.

    A linear ZMP is a particular solution (``p'' = 0``), so ``e = c - p(tau)`` obeys ``e'' = omega^2 e``:
    ``e(dt) = e0 cosh(omega dt) + (e0' / omega) sinh(omega dt)`` with ``e0' = v - p_rate``.
    """
    c, v, p, p_rate = (np.asarray(a, dtype=float) for a in (c, v, p, p_rate))
    e0, de0 = c - p, v - p_rate
    ch, sh = math.cosh(omega * dt), math.sinh(omega * dt)
    e1 = e0 * ch + de0 / omega * sh
    de1 = e0 * omega * sh + de0 * ch
    return p + p_rate * dt + e1, p_rate + de1
