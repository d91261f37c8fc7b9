"""Footstep planner: from walking commands and the standing feet to a :class:`FootstepPlan`.

The plan has three parts, in the timing convention of :mod:`walker.gait.footsteps`:

* **Start from standing.** Footsteps 0 and 1 are the standing feet. Footstep 0 (the foot that swings first)
  lasts ``standing_time``, all double support; footstep 1 (the first support foot) begins with the *start
  double support*, during which the ZMP moves onto it, followed by the first single support.
* **Walking.** Walking footstep k lands at t_k and is the support for one ``step_duration`` (a double support
  share then single support). It is placed around the body path B(t) (:mod:`walker.gait.body_path`, the
  integral of the commanded twist, starting to move one step before the first touch-down so that the first
  step is half a stride):

      foot_k = B(t_k) * (0, dy_lead, dtheta_lead) * (0, s_k w_c / 2, 0),        s_k = +1 left, -1 right

  where (dx, dy, dtheta) is the body's motion over the next step in the frame of B(t_k), and the lead terms
  keep dy (dtheta) only for the foot on the side the body moves (turns) towards, zero for the other foot. So
  lateral and turning steps are led by the foot in the direction of motion, which opens the stance by 2 v_y T
  (2 omega T) and the other foot closes it back to w_c: the feet never toe in. w_c is the step width w, except
  walking sideways: there the stance alternates between w_c and w_c + 2 |dy|, and w_c = max(w - |dy|, minimum
  width) centres it on w (:func:`lateral_closed_width`: the widest stance, where the swing leg's ankle roll
  reaches its range, is |dy| narrower). No touch-down comes closer than the minimum step width to the support
  foot. Forward motion is sampled at t_k for both feet, giving ordinary alternating steps of v_x T.
* **Stop.** After the last walking step the other foot steps beside it (same yaw, w apart): a half stride. The
  last footstep of the plan is the *final double support*, during which the ZMP moves to the midpoint of the
  last two footsteps, where the robot stands from ``t_final`` on. If the last walking step already left the
  feet side by side, w apart (turning walks ending on the trailing foot), no closing step is added; a lateral
  walk ending on its trailing foot (w_c apart) gets a closing step of w - w_c outward.

A command change (a schedule of ``(t, WalkCommand)``) takes effect at the first touch-down t_k at or after its
time: that footstep's timing, width and lead follow the new command, and so does the body twist from t_k on,
so the footstep after it is the first one spaced at the new speed.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from walker.errors import ConfigError, check_choice, check_finite, check_range
from walker.gait.body_path import BodyPath, Twist, integrate_twist
from walker.gait.command import WalkCommand
from walker.gait.footsteps import Footstep, FootstepPlan, Side, other_side

Pose2 = tuple[float, float, float]  # (x [m], y [m], yaw [rad]) of a sole frame in the world


def wrap_angle(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class WalkPlan:
    """A planned walk: the footsteps and the body path they were placed around."""

    footsteps: FootstepPlan
    body: BodyPath
    n_walking_steps: int  # footsteps placed by walking (not the standing feet, not the closing step)


def _pose2(name: str, pose: Sequence[float]) -> Pose2:
    values = tuple(float(v) for v in pose)
    if len(values) != 3:
        raise ConfigError(f"{name} must be a sole pose (x, y, yaw), got {len(values)} values")
    check_finite(name, values)
    return values[0], values[1], values[2]


def _sign(side: Side) -> float:
    return 1.0 if side == "left" else -1.0


def _place(body: np.ndarray, side: Side, command: WalkCommand) -> tuple[float, float, float]:
    """Sole pose of a walking footstep of ``side`` landing when the body is at ``body`` (module docstring)."""
    s = _sign(side)
    T = command.step_duration
    _dx, dy, dth = integrate_twist((0.0, 0.0, 0.0), command.speed_x, command.speed_y, command.turn_rate, T)
    dy_lead = dy if s * dy > 0.0 else 0.0
    dth_lead = dth if s * dth > 0.0 else 0.0
    x, y, th = (float(v) for v in body)
    c, sn = math.cos(th), math.sin(th)
    x, y = x - sn * dy_lead, y + c * dy_lead
    th += dth_lead
    half = 0.5 * s * lateral_closed_width(command)
    return x - math.sin(th) * half, y + math.cos(th) * half, th


def lateral_closed_width(command: WalkCommand) -> float:
    """[m] Sole-frame distance a lateral walk's trailing foot closes the stance to (module docstring).

    The stance alternates between this and this + 2 |v_y| T; centring it on the step width, ``w - |v_y| T``, but
    never closer than ``limits.min_step_width``, keeps the widest stance (and the swing foot's distance from the
    body) |v_y| T smaller than closing to w. Why: a wide stance puts the swing leg's ankle roll at its inward
    limit, the sole tilts and the measured ZMP leaves the reference at the touch-downs (docs/walking.md).
    Forward walks and turns (v_y = 0) keep w.
    """
    _dx, dy, _dth = integrate_twist(
        (0.0, 0.0, 0.0), command.speed_x, command.speed_y, command.turn_rate, command.step_duration
    )
    w = command.step_width
    return min(w, max(w - abs(dy), command.limits.min_step_width))


def _in_frame(of: Footstep, x: float, y: float) -> tuple[float, float]:
    """(x, y) in the sole frame of footstep ``of``."""
    c, s = math.cos(of.yaw), math.sin(of.yaw)
    dx, dy = x - of.x, y - of.y
    return c * dx + s * dy, -s * dx + c * dy


class _Schedule:
    def __init__(self, command: WalkCommand | Sequence[tuple[float, WalkCommand]]) -> None:
        if isinstance(command, WalkCommand):
            items = [(-math.inf, command)]
        else:
            items = [(float(t), c) for t, c in command]
            if not items:
                raise ConfigError("the command schedule is empty; give at least one (t, WalkCommand)")
            for i, (t, c) in enumerate(items):
                if not isinstance(c, WalkCommand):
                    raise ConfigError(f"command schedule entry {i} is a {type(c).__name__}, not a WalkCommand")
                check_finite(f"command schedule time {i}", t)
            if any(b[0] < a[0] for a, b in itertools.pairwise(items)):
                raise ConfigError(f"command schedule times must increase, got {[t for t, _ in items]}")
        self.items = items

    def at(self, t: float) -> WalkCommand:
        cmd = self.items[0][1]
        for ti, c in self.items:
            if ti <= t + 1e-12:
                cmd = c
        return cmd


def _default_first_swing(command: WalkCommand) -> Side:
    """The foot on the side of the lateral motion leads; else the side of the turn; else the left foot."""
    if command.speed_y != 0.0:
        return "left" if command.speed_y > 0.0 else "right"
    if command.turn_rate != 0.0:
        return "left" if command.turn_rate > 0.0 else "right"
    return "left"


class FootstepPlanner:
    """Plans walks from standing feet (see the module docstring for the gait it produces).

    Args:
        start_double_support: [s] length of the first weight transfer onto the support foot; default one step
            duration of the first command.
        final_double_support: [s] length of the final transfer to standing; default one step duration of the
            last command.
        standing_time: [s] support time of footstep 0 (all double support, nothing swings); default the start
            double support, 0 for a zero-length footstep 0. What the ZMP does meanwhile is the reference
            generator's choice: :func:`walker.lipm.reference.zmp_waypoints` treats footstep 0 as a support and
            moves the ZMP from the midpoint onto the first-swing foot (the anticipatory shift of human gait
            initiation) before the start double support moves it onto the support foot; a generator that holds
            the midpoint while standing sees a pause. With a zero-length footstep 0, zmp_waypoints would jump
            to footstep 0 at t_start, so keep standing_time > 0 with it.
    """

    def __init__(
        self,
        start_double_support: float | None = None,
        final_double_support: float | None = None,
        standing_time: float | None = None,
    ) -> None:
        if standing_time is not None:
            check_range("standing_time", standing_time, 0.0, unit="s")
        self.standing_time = standing_time
        if start_double_support is not None:
            check_range("start_double_support", start_double_support, 0.0, lo_open=True, unit="s")
        if final_double_support is not None:
            check_range("final_double_support", final_double_support, 0.0, lo_open=True, unit="s")
        self.start_double_support = start_double_support
        self.final_double_support = final_double_support

    def plan(
        self,
        command: WalkCommand | Sequence[tuple[float, WalkCommand]],
        *,
        left: Pose2 | None = None,
        right: Pose2 | None = None,
        t_start: float = 0.0,
        n_steps: int | None = None,
        duration: float | None = None,
        first_swing: Side | None = None,
    ) -> WalkPlan:
        """Plan a walk from standing to standing.

        Args:
            command: one command, or a schedule ``[(t, command), ...]`` (increasing t; the first applies from
                the start whatever its time).
            left, right: standing sole poses (x, y, yaw); default side by side at the origin, one step
                width apart.
            t_start: [s] time the start double support begins.
            n_steps: number of walking footsteps (>= 1), excluding the standing feet and the closing step.
            duration: [s] alternatively, the longest walk whose plan (start to ``t_final``) fits in
                ``duration``.
            first_swing: the foot that steps first; default the foot on the side of the lateral motion or
                turn, else the left one.

        Raises:
            ConfigError: on bad arguments, or a duration too short for a single step.
        """
        schedule = _Schedule(command)
        cmd0 = schedule.at(t_start)
        check_finite("t_start", t_start)
        w0 = cmd0.step_width
        left_pose = (0.0, 0.5 * w0, 0.0) if left is None else _pose2("left", left)
        right_pose = (0.0, -0.5 * w0, 0.0) if right is None else _pose2("right", right)
        if (n_steps is None) == (duration is None):
            raise ConfigError("give exactly one of n_steps (number of walking steps) and duration [s]")
        if n_steps is not None and (isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 1):
            raise ConfigError(f"n_steps = {n_steps!r}; valid range is integers >= 1")
        if duration is not None:
            check_range("duration", duration, 0.0, lo_open=True, unit="s")
        side0 = _default_first_swing(cmd0) if first_swing is None else first_swing
        check_choice("first_swing", side0, ("left", "right"))
        pose = {"left": left_pose, "right": right_pose}

        start_ds = cmd0.step_duration if self.start_double_support is None else self.start_double_support
        t_shift = t_start + (start_ds if self.standing_time is None else self.standing_time)
        stand_swing = Footstep(side0, *pose[side0], t_start, t_shift, t_shift - t_start)
        t_land = t_shift + start_ds + cmd0.single_support_time
        stand_support = Footstep(other_side(side0), *pose[other_side(side0)], t_shift, t_land, start_ds)
        (lx, ly, lth), (rx, ry, rth) = left_pose, right_pose
        yaw_mid = lth + 0.5 * wrap_angle(rth - lth)
        body_start = (0.5 * (lx + rx), 0.5 * (ly + ry), yaw_mid)
        knots = [Twist(t_land - cmd0.step_duration, cmd0.speed_x, cmd0.speed_y, cmd0.turn_rate)]

        walking: list[Footstep] = []
        best: list[Footstep] | None = None
        limit = math.inf if duration is None else t_start + duration + 1e-9
        for step in self._walking(schedule, side0, t_land, body_start, knots, [stand_swing, stand_support]):
            walking.append(step)
            if n_steps is not None:
                if len(walking) == n_steps:
                    best = walking
                    break
                continue
            ending = self._ending([stand_swing, stand_support, *walking], schedule)
            if ending[-1].t_end > limit:
                break
            best = list(walking)
        if best is None:
            need = self._ending([stand_swing, stand_support, *walking[:1]], schedule)[-1].t_end - t_start
            raise ConfigError(
                f"duration = {duration!r} s is too short for one step; valid range is >= {need:g} s "
                f"(start, one step and stop)"
            )
        steps = self._ending([stand_swing, stand_support, *best], schedule)
        # The body path stops at the last walking touch-down (where a forward walk's feet end up side by
        # side).
        t_stop = best[-1].t_begin
        knots_used = [k for k in knots if k.t < t_stop] + [Twist(t_stop, 0.0, 0.0, 0.0)]
        return WalkPlan(FootstepPlan.of(steps), BodyPath(body_start, knots_used), len(best))

    def _walking(
        self,
        schedule: _Schedule,
        side0: Side,
        t_land: float,
        body_start: Pose2,
        knots: list[Twist],
        previous: list[Footstep],
    ) -> Iterator[Footstep]:
        """Endless walking footsteps; appends the body twist knots it uses to ``knots``."""
        side = side0
        body = np.asarray(body_start, dtype=float)
        body_t = knots[0].t
        prev = previous[-1]
        while True:
            cmd = schedule.at(t_land)
            k = knots[-1]
            body = integrate_twist(body, k.v_x, k.v_y, k.omega, t_land - body_t)
            body_t = t_land
            if (cmd.speed_x, cmd.speed_y, cmd.turn_rate) != (k.v_x, k.v_y, k.omega):
                knots.append(Twist(t_land, cmd.speed_x, cmd.speed_y, cmd.turn_rate))
            x, y, th = _place(body, side, cmd)
            # A command change, or a turn opening the feet while the stance is closed to the minimum width, can
            # bring the new foot closer than the minimum width to the support foot: move it out along the support
            # foot's lateral axis (-sin, cos) by the shortfall -gap, on its own side.
            _xr, yr = _in_frame(prev, x, y)
            gap = _sign(side) * yr - cmd.limits.min_step_width
            if gap < 0.0:
                c, s = math.cos(prev.yaw), math.sin(prev.yaw)
                x, y = x + s * _sign(side) * gap, y - c * _sign(side) * gap
            t_end = t_land + cmd.step_duration
            step = Footstep(side, x, y, th, t_land, t_end, min(cmd.double_support_time, t_end - t_land))
            yield step
            prev = step
            side = other_side(side)
            t_land = step.t_end

    def _ending(self, steps: list[Footstep], schedule: _Schedule) -> list[Footstep]:
        """``steps`` (standing feet + walking) completed with the closing step and final double support."""
        last, before = steps[-1], steps[-2]
        cmd = schedule.at(last.t_begin)
        final_ds = cmd.step_duration if self.final_double_support is None else self.final_double_support
        s = _sign(last.side)
        bx, by = (
            last.x + math.sin(last.yaw) * s * cmd.step_width,
            last.y - math.cos(last.yaw) * s * cmd.step_width,
        )
        beside = math.hypot(bx - before.x, by - before.y) < 1e-6 and abs(wrap_angle(last.yaw - before.yaw)) < 1e-6
        if beside:
            t_end = last.t_begin + final_ds
            return [
                *steps[:-1],
                Footstep(last.side, last.x, last.y, last.yaw, last.t_begin, t_end, t_end - last.t_begin),
            ]
        t_end = last.t_end + final_ds
        closing = Footstep(other_side(last.side), bx, by, last.yaw, last.t_end, t_end, t_end - last.t_end)
        return [*steps, closing]


def plan_walk(command: WalkCommand | Sequence[tuple[float, WalkCommand]], **kwargs) -> FootstepPlan:
    """The footsteps of :meth:`FootstepPlanner.plan` with default start and stop (same keywords)."""
    return FootstepPlanner().plan(command, **kwargs).footsteps
