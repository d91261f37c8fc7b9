"""Reference ZMP from a footstep plan, of a configurable shape (paper objective 1), and lunges applied to
plans.

Shape. During the single support on a footstep the ZMP runs at constant speed along a polyline given in the
foot's sole frame (x forward along the foot, y *inward*, towards the other foot, so one shape serves both
feet); the default runs from a heel point to a toe point, which keeps the CoM speed constant in the walking
direction. During the double support at the start of each footstep the ZMP moves linearly from where it was
(the end of the previous footstep's polyline) to the start of this one. The plan starts with the ZMP between
the two standing feet (footsteps 0 and 1) and ends there between the last two footsteps, reached at the end of
the last footstep's double support. Yaw rotates the shape with the foot, so arbitrary plans (turns, side
steps) work.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from walker.errors import ConfigError, check_finite, check_range
from walker.gait.footsteps import Footstep, FootstepPlan
from walker.lipm.lunge import LungeShare


@dataclass(frozen=True)
class ZmpShape:
    """The ZMP's path over a support foot: sole-frame points (x forward [m], y inward [m]) run at constant
    speed."""

    points: tuple[tuple[float, float], ...] = ((-0.01, 0.0), (0.02, 0.0))

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
            raise ConfigError(f"ZmpShape.points must be a sequence of (x, y) pairs, got shape {pts.shape}")
        check_finite("ZmpShape.points", pts)
        object.__setattr__(self, "points", tuple((float(a), float(b)) for a, b in pts))

    def world(self, step: Footstep) -> np.ndarray:
        """The shape's points in the world frame for ``step``, (n, 2)."""
        pts = np.asarray(self.points)
        inward = -1.0 if step.side == "left" else 1.0
        c, s = np.cos(step.yaw), np.sin(step.yaw)
        local_x, local_y = pts[:, 0], inward * pts[:, 1]
        return np.column_stack([step.x + c * local_x - s * local_y, step.y + s * local_x + c * local_y])

    def fractions(self) -> np.ndarray:
        """Arc-length fraction of every point, 0 .. 1 (evenly spaced if the path has no length)."""
        pts = np.asarray(self.points)
        seg = np.hypot(*np.diff(pts, axis=0).T) if len(pts) > 1 else np.zeros(0)
        total = float(seg.sum())
        if len(pts) == 1:
            return np.zeros(1)
        if total == 0.0:
            return np.linspace(0.0, 1.0, len(pts))
        return np.concatenate([[0.0], np.cumsum(seg) / total])


def zmp_waypoints(plan: FootstepPlan, shape: ZmpShape = ZmpShape()) -> tuple[np.ndarray, np.ndarray]:
    """Times (m,) [s] and world points (m, 2) [m] of the piecewise-linear reference; times are
    non-decreasing."""
    steps = plan.steps
    times = [steps[0].t_begin]
    points = [0.5 * (np.array([steps[0].x, steps[0].y]) + np.array([steps[1].x, steps[1].y]))]
    frac = shape.fractions()
    single_point = len(frac) == 1
    if single_point:  # a fixed ZMP per foot: hold it for the whole single support
        frac = np.array([0.0, 1.0])
    for step in steps[:-1]:
        if step is steps[0] and step.t_end <= step.t_single:
            # a standing stance without single support (how walker.gait's planner starts a walk): the ZMP stays
            # between the feet until the next footstep's weight transfer begins
            times.append(step.t_end)
            points.append(points[0])
            continue
        world = shape.world(step)
        if single_point:
            world = np.vstack([world, world])
        t_single = step.t_single
        times.extend(t_single + frac * (step.t_end - t_single))
        points.extend(world)
    last, prev = steps[-1], steps[-2]
    times.append(last.t_single)
    points.append(0.5 * (np.array([last.x, last.y]) + np.array([prev.x, prev.y])))
    return np.asarray(times), np.asarray(points)


def reference_zmp(
    plan: FootstepPlan, dt: float, shape: ZmpShape = ZmpShape(), t_end: float | None = None
) -> np.ndarray:
    """The reference ZMP sampled at frames k dt, k = 0 .. round(t_end / dt), as (frames, 2) world (x, y) [m].

    Before the plan's first waypoint the reference holds the start point, after the last one the end point.
    Where two waypoints share a time (no double support) the reference jumps, and the later waypoint holds
    from then on.
    """
    if not isinstance(plan, FootstepPlan):
        raise ConfigError(f"reference_zmp: plan must be a FootstepPlan, got {type(plan).__name__}")
    check_range("reference_zmp.dt", dt, lo=0.0, lo_open=True, unit="s")
    t_end = plan.t_final if t_end is None else check_range("reference_zmp.t_end", t_end, lo=0.0, unit="s")
    times, points = zmp_waypoints(plan, shape)
    ts = np.arange(round(t_end / dt) + 1) * dt
    return sample_piecewise_linear(times, points, ts)


def sample_piecewise_linear(times: np.ndarray, points: np.ndarray, ts: np.ndarray) -> np.ndarray:
    """Linear interpolation through (times, points) at ``ts``, holding the ends; equal times make a jump."""
    idx = np.clip(np.searchsorted(times, ts, side="right") - 1, 0, len(times) - 1)
    nxt = np.minimum(idx + 1, len(times) - 1)
    span = times[nxt] - times[idx]
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where(span > 0, (ts - times[idx]) / np.where(span > 0, span, 1.0), 0.0)
    w = np.clip(w, 0.0, 1.0)[:, None]
    return (1.0 - w) * points[idx] + w * points[nxt]


def footstep_for_frame(plan: FootstepPlan, frame: int, dt: float) -> int | None:
    """Index of the first footstep that lands at or after frame ``frame`` (the lunge step), or None."""
    t = frame * dt
    for i, step in enumerate(plan.steps):
        if step.t_begin >= t - 1e-9:
            return i
    return None


def shifted_plan(
    plan: FootstepPlan, shares: Sequence[LungeShare], dt: float, planes: Sequence[str] = ("x", "y")
) -> tuple[FootstepPlan, list[str]]:
    """Apply each lunge share to the footsteps from its lunge step on (FootstepPlan.shifted).

    ``planes`` names the world axis of every entry of ``share.m`` ("x" or "y"). Returns the new plan and a
    note for every share whose frame lies beyond the plan's last landing (nothing to shift).
    """
    for p in planes:
        if p not in ("x", "y"):
            raise ConfigError(f"shifted_plan: planes entries must be 'x' or 'y', got {p!r}")
    notes = []
    for s in shares:
        m = np.atleast_1d(s.m)
        if m.shape[0] != len(planes):
            raise ConfigError(f"shifted_plan: share has {m.shape[0]} planes but planes = {tuple(planes)}")
        i = footstep_for_frame(plan, s.frame, dt)
        if i is None:
            notes.append(
                f"share of the error at frame {s.error_frame} starts at frame {s.frame}, after the "
                "plan's last landing; no footstep moved"
            )
            continue
        d = dict(zip(planes, m.tolist(), strict=True))
        plan = plan.shifted(i, d.get("x", 0.0), d.get("y", 0.0))
    return plan, notes
