"""Walking commands, the body path and the footstep planner."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from walker.errors import ConfigError
from walker.gait import (
    BodyPath,
    FootstepPlanner,
    Twist,
    WalkCommand,
    WalkLimits,
    integrate_twist,
    phase_at,
    plan_walk,
    swing_phases,
)
from walker.gait.planner import lateral_closed_width, wrap_angle


def in_frame(ref, step):
    """(x, y, yaw) of ``step`` in the sole frame of ``ref``."""
    c, s = math.cos(ref.yaw), math.sin(ref.yaw)
    dx, dy = step.x - ref.x, step.y - ref.y
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(step.yaw - ref.yaw)


# ----------------------------------------------------------------------------------------------- commands


def test_paper_and_issue_gaits_are_accepted():
    for kw in (
        dict(speed_x=0.05, step_duration=1.0),
        dict(speed_x=0.10, step_duration=0.5),
        dict(speed_y=0.03, step_duration=1.0),
        dict(turn_rate=0.2, step_duration=1.0),
        dict(speed_x=-0.05, step_duration=1.0),
    ):
        WalkCommand(**kw)


def test_speed_limit_comes_from_the_step_length_at_this_step_duration():
    # 0.1 m/s with 1 s steps is a 0.1 m step, beyond the 0.08 m forward step limit
    with pytest.raises(
        ConfigError,
        match=r"WalkCommand.speed_x = 0.1 m/s is out of range; "
        r"valid range is \[-0.05, 0.08\] m/s",
    ):
        WalkCommand(speed_x=0.1, step_duration=1.0)
    # with 0.25 s steps the speed limit binds instead of the step limit
    with pytest.raises(ConfigError, match=r"valid range is \[-0.1, 0.2\] m/s \(speed limits"):
        WalkCommand(speed_x=0.25, step_duration=0.25)
    # lateral steps are led by one foot that opens 2 v T: 0.05 m/s at 1 s opens 0.1 m > 0.08 m
    with pytest.raises(ConfigError, match=r"speed_y = -0.05 m/s is out of range; valid range is \[-0.04, 0.04\]"):
        WalkCommand(speed_y=-0.05, step_duration=1.0)
    with pytest.raises(ConfigError, match=r"turn_rate = 0.3 rad/s is out of range; valid range is \[-0.25, 0.25\]"):
        WalkCommand(turn_rate=0.3, step_duration=1.0)


def test_timing_and_width_are_validated():
    with pytest.raises(ConfigError, match=r"double_support = 1 is out of range; valid range is \[0, 1\)"):
        WalkCommand(double_support=1)
    with pytest.raises(ConfigError, match=r"step_duration = 0.1 s is out of range; valid range is \[0.2, 2\] s"):
        WalkCommand(step_duration=0.1)
    with pytest.raises(ConfigError, match=r"step_width = 0.05 m is out of range; valid range is \[0.08, 0.16\] m"):
        WalkCommand(step_width=0.05)
    with pytest.raises(ConfigError, match=r"WalkLimits\.max_step_forward = -1"):
        WalkLimits(max_step_forward=-1)
    big = WalkLimits(max_speed_forward=1.0, max_step_forward=0.5)
    assert WalkCommand(speed_x=0.4, step_duration=1.0, limits=big).speed_x == 0.4
    c = WalkCommand(step_duration=0.5, double_support=0.2)
    assert c.double_support_time == pytest.approx(0.1) and c.single_support_time == pytest.approx(0.4)


# ----------------------------------------------------------------------------------------------- body path


def test_twist_integration_matches_the_ode():
    v_x, v_y, w, tau = 0.1, -0.04, 0.7, 2.3
    start = (0.3, -0.2, 1.1)

    def f(_t, s):
        c, sn = math.cos(s[2]), math.sin(s[2])
        return [c * v_x - sn * v_y, sn * v_x + c * v_y, w]

    ref = solve_ivp(f, (0, tau), start, rtol=1e-12, atol=1e-13).y[:, -1]
    assert np.allclose(integrate_twist(start, v_x, v_y, w, tau), ref, atol=1e-10)
    # omega -> 0 is the straight line, continuously
    assert np.allclose(
        integrate_twist(start, v_x, v_y, 1e-12, tau), integrate_twist(start, v_x, v_y, 0.0, tau), atol=1e-12
    )
    straight = integrate_twist((0, 0, 0), v_x, v_y, 0.0, tau)
    assert np.allclose(straight, [v_x * tau, v_y * tau, 0.0])
    # the flow composes
    mid = integrate_twist(start, v_x, v_y, w, 1.0)
    assert np.allclose(
        integrate_twist(mid, v_x, v_y, w, tau - 1.0), integrate_twist(start, v_x, v_y, w, tau), atol=1e-14
    )


def test_body_path_holds_still_before_the_first_knot_and_follows_knots():
    path = BodyPath((1.0, 2.0, 0.5), [Twist(1.0, 0.1, 0.0, 0.2), Twist(3.0, 0.0, 0.0, 0.0)])
    assert np.array_equal(path.pose_at(0.0), [1.0, 2.0, 0.5])
    end = integrate_twist((1.0, 2.0, 0.5), 0.1, 0.0, 0.2, 2.0)
    assert np.allclose(path.pose_at(10.0), end) and np.allclose(path.pose_at(3.0), end)
    assert path.twist_at(2.0).omega == 0.2 and path.twist_at(0.0).v_x == 0.0
    with pytest.raises(ConfigError, match="increasing time"):
        BodyPath((0, 0, 0), [Twist(2.0, 0, 0, 0), Twist(1.0, 0, 0, 0)])


# ----------------------------------------------------------------------------------------------- planner


def _check_plan_invariants(plan, min_width=0.08 - 1e-9):
    """Alternating sides, contiguous timing; every touch-down at least the minimum width beside the support
    foot.

    (The planner guarantees the width for the touch-down in the support-foot frame; the lift-off foot, seen
    from a support foot yawed against it, can come a little closer, but stays well on its own side.)
    """
    for a, b in zip(plan.steps, plan.steps[1:], strict=False):
        assert a.side != b.side
        assert b.t_begin == pytest.approx(a.t_end, abs=1e-12)
    for sw in swing_phases(plan):
        support = plan[sw.index - 1]
        sgn = 1.0 if sw.side == "left" else -1.0
        assert sgn * in_frame(support, sw.touchdown)[1] >= min_width
        # (a lateral walk closes its stance down to the minimum width, so a yawed lift-off foot can be ~0.06 m in)
        assert sgn * in_frame(support, sw.liftoff)[1] >= 0.055


def test_forward_walk_starts_with_a_half_stride_and_stops_side_by_side():
    cmd = WalkCommand(speed_x=0.05, step_duration=1.0, double_support=0.2, step_width=0.1)
    wp = FootstepPlanner().plan(cmd, n_steps=6)
    plan = wp.footsteps
    _check_plan_invariants(plan)
    assert wp.n_walking_steps == 6 and len(plan) == 2 + 6 + 1
    # standing feet, then the first support (right: the left foot swings first by default)
    assert [s.side for s in plan[:3]] == ["left", "right", "left"]
    # footstep 0 stands for one step duration (default standing_time), then the start double support
    assert (plan[0].t_begin, plan[0].t_end, plan[0].double_support) == (0.0, 1.0, 1.0)
    assert plan[1].double_support == pytest.approx(1.0) and plan[1].t_end == pytest.approx(2.8)
    xs = [s.x for s in plan]
    # every walking footstep lands v T ahead of the other foot; the first moves its foot by v T (half a
    # stride), later ones by 2 v T
    assert np.allclose(np.diff(xs[1:-1]), 0.05)
    assert xs[2] - xs[0] == pytest.approx(0.05) and xs[4] - xs[2] == pytest.approx(0.10)
    for s in plan[2:-1]:
        assert s.t_end - s.t_begin == pytest.approx(1.0) and s.double_support == pytest.approx(0.2)
        assert abs(s.y) == pytest.approx(0.05)
    last, closing = plan[-2], plan[-1]
    assert closing.x == pytest.approx(last.x) and closing.y - last.y == pytest.approx(
        -0.1 if closing.side == "right" else 0.1
    )
    assert closing.double_support == pytest.approx(closing.t_end - closing.t_begin) == pytest.approx(1.0)
    assert np.allclose(wp.body.pose_at(plan.t_final), [last.x, 0.0, 0.0])


def test_lateral_steps_are_led_by_the_foot_in_the_direction_of_motion():
    # closed stance w - |v| T, never below the minimum width 0.08 m: 1 s steps clamp (0.07 -> 0.08), 0.5 s do not
    for v, T, closed in ((0.03, 1.0, 0.08), (-0.03, 1.0, 0.08), (0.03, 0.5, 0.085)):
        cmd = WalkCommand(speed_y=v, step_duration=T, step_width=0.1)
        assert lateral_closed_width(cmd) == pytest.approx(closed)
        lead = "left" if v > 0 else "right"
        opened = closed + 2 * abs(v) * T
        for n in (4, 5):
            plan = plan_walk(cmd, n_steps=n)
            _check_plan_invariants(plan, min_width=closed - 1e-12)
            assert plan[2].side == lead
            seps = [abs(b.y - a.y) for a, b in zip(plan.steps[1:-1], plan.steps[2:-1], strict=False)]
            # the first step leaves the standing width w; then a leading step opens the stance to closed + 2 v T
            # and the trailing step closes it again: the stance alternates about w (0.5 s steps: exactly)
            assert seps[0] == pytest.approx(0.05 + 0.5 * closed + 2 * abs(v) * T)
            assert np.allclose(seps[1:], [opened if i % 2 else closed for i in range(len(seps) - 1)])
            assert all(s.x == pytest.approx(0.0) for s in plan)
            # the walk ends standing at the commanded width, with a closing step (which moves the leader out to
            # w after a trailing step, or brings the trailer in after a leading one)
            assert len(plan) == 2 + n + 1
            assert abs(plan[-1].y - plan[-2].y) == pytest.approx(0.1)
            assert plan[-1].double_support == pytest.approx(plan[-1].t_end - plan[-1].t_begin)


def test_forward_walks_and_turns_keep_the_step_width():
    assert lateral_closed_width(WalkCommand(speed_x=0.05, step_duration=1.0, step_width=0.1)) == 0.1
    assert lateral_closed_width(WalkCommand(turn_rate=0.2, step_duration=1.0, step_width=0.1)) == 0.1
    # a width already at the minimum stays there
    assert lateral_closed_width(WalkCommand(speed_y=0.02, step_duration=1.0, step_width=0.08)) == 0.08


def test_turning_opens_the_leading_foot_and_never_toes_in():
    w = 0.2
    cmd = WalkCommand(turn_rate=w, step_duration=1.0, step_width=0.1)
    plan = plan_walk(cmd, n_steps=6)
    _check_plan_invariants(plan)
    assert plan[2].side == "left"
    for i in range(2, len(plan)):
        # relative yaw of the left foot w.r.t. the right one: 2 w T after a left step, 0 after a right step
        left = plan[i] if plan[i].side == "left" else plan[i - 1]
        right = plan[i] if plan[i].side == "right" else plan[i - 1]
        rel = wrap_angle(left.yaw - right.yaw)
        assert rel == pytest.approx(2 * w if plan[i].side == "left" else 0.0, abs=1e-12)
        # turning in place: both soles stay on the circle of radius w/2 about the start centre, so they are w
        # apart when parallel and w cos(w T) apart when the leading foot has opened by 2 w T
        for foot in (left, right):
            assert math.hypot(foot.x, foot.y) == pytest.approx(0.05)
        assert math.hypot(left.x - right.x, left.y - right.y) == pytest.approx(0.1 * math.cos(w) if rel else 0.1)
    assert wrap_angle(plan[-1].yaw - plan[-2].yaw) == pytest.approx(0.0, abs=1e-12)


def test_random_commands_and_schedules_never_cross_the_feet_or_exceed_step_limits():
    rng = np.random.default_rng(7)
    lim = WalkLimits()
    for _ in range(40):
        T = float(rng.uniform(0.3, 1.2))
        cmds = []
        for _k in range(3):
            cmds.append(
                WalkCommand(
                    speed_x=float(rng.uniform(-0.04, 0.06) / T),
                    speed_y=float(rng.uniform(-0.035, 0.035) / T),
                    turn_rate=float(rng.uniform(-0.2, 0.2) / T),
                    step_duration=T,
                    step_width=float(rng.uniform(0.09, 0.12)),
                )
            )
        plan = plan_walk([(0.0, cmds[0]), (3 * T, cmds[1]), (6 * T, cmds[2])], n_steps=12)
        _check_plan_invariants(plan)
        for sw in swing_phases(plan):
            dx, _, dyaw = in_frame(plan[sw.index - 1], sw.touchdown)
            assert -lim.max_step_backward - 0.03 <= dx <= lim.max_step_forward + 0.03
            assert abs(dyaw) <= lim.max_step_yaw + 1e-9


def test_command_change_takes_effect_at_the_next_touch_down():
    slow, fast = WalkCommand(speed_x=0.04, step_duration=0.5), WalkCommand(speed_x=0.08, step_duration=0.5)
    plan = plan_walk([(0.0, slow), (2.0, fast)], n_steps=8)
    for a, b in zip(plan.steps[1:-1], plan.steps[2:-1], strict=False):
        # the first touch-down after t = 2 s switches the body twist; the footstep after it is spaced anew
        assert b.x - a.x == pytest.approx(0.04 if a.t_begin >= 2.0 else 0.02)


def test_duration_mode_fits_the_longest_walk():
    cmd = WalkCommand(speed_x=0.05, step_duration=1.0)
    plan = plan_walk(cmd, duration=10.0, t_start=0.5)
    assert plan.t_final <= 10.5 + 1e-12
    n = len(plan) - 3
    assert plan_walk(cmd, n_steps=n + 1, t_start=0.5).t_final > 10.5
    with pytest.raises(ConfigError, match=r"duration = 1.0 s is too short for one step; valid range is >= 4.8 s"):
        plan_walk(cmd, duration=1.0)
    with pytest.raises(ConfigError, match="exactly one of n_steps"):
        plan_walk(cmd)
    with pytest.raises(ConfigError, match="n_steps = 0"):
        plan_walk(cmd, n_steps=0)
    with pytest.raises(ConfigError, match="first_swing = 'middle'"):
        plan_walk(cmd, n_steps=2, first_swing="middle")


def test_standing_feet_are_respected_and_a_turned_start_walks_along_its_heading():
    yaw = 0.7
    c, s = math.cos(yaw), math.sin(yaw)
    left = (0.3 - s * 0.05, 0.1 + c * 0.05, yaw)
    right = (0.3 + s * 0.05, 0.1 - c * 0.05, yaw)
    plan = plan_walk(
        WalkCommand(speed_x=0.05, step_duration=1.0), left=left, right=right, n_steps=4, first_swing="right"
    )
    assert (plan[0].side, plan[0].x, plan[0].y) == ("right", right[0], right[1])
    assert (plan[1].side, plan[1].x, plan[1].y) == ("left", left[0], left[1])
    fwd = [in_frame(plan[1], st)[0] for st in plan]
    assert np.allclose(np.diff(fwd[1:-1]), 0.05)
    assert all(st.yaw == pytest.approx(yaw) for st in plan)


def test_standing_time_delays_the_walk_and_keeps_footstep_zero_swing_free():
    cmd = WalkCommand(speed_x=0.05, step_duration=1.0, double_support=0.2)
    plain = FootstepPlanner(standing_time=0.0).plan(cmd, n_steps=3).footsteps
    assert plain[0].t_begin == plain[0].t_end == 0.0
    waiting = FootstepPlanner(standing_time=0.5, start_double_support=0.3).plan(cmd, n_steps=3).footsteps
    s0, s1 = waiting[0], waiting[1]
    assert (s0.t_begin, s0.t_end, s0.double_support) == (0.0, 0.5, 0.5)
    assert (s1.t_begin, s1.double_support) == (0.5, pytest.approx(0.3))
    assert s1.t_end == pytest.approx(0.5 + 0.3 + 0.8)
    assert [s.side for s in waiting] == [s.side for s in plain]
    assert np.allclose([(s.x, s.y) for s in waiting], [(s.x, s.y) for s in plain], atol=1e-15)
    assert swing_phases(waiting)[0].index == 2 and phase_at(waiting, 0.25).swing is None
    with pytest.raises(ConfigError, match=r"standing_time = -1 s is out of range"):
        FootstepPlanner(standing_time=-1)


def test_gait_phases_name_the_swinging_foot():
    plan = plan_walk(WalkCommand(speed_x=0.05, step_duration=1.0, double_support=0.2), n_steps=3)
    swings = swing_phases(plan)
    assert len(swings) == len(plan) - 2
    for sw in swings:
        assert sw.liftoff is plan[sw.index - 2] and sw.touchdown is plan[sw.index]
        assert sw.side == sw.touchdown.side == sw.liftoff.side
        assert sw.t_liftoff == pytest.approx(plan[sw.index - 1].t_single)
        assert sw.t_touchdown == pytest.approx(plan[sw.index].t_begin)
    ph = phase_at(plan, -1.0)
    assert ph.double_support and ph.swing is None and ph.left is plan[0] and ph.right is plan[1]
    ph = phase_at(plan, 0.5)  # standing (footstep 0)
    assert ph.double_support and ph.index == 0 and ph.swing is None
    ph = phase_at(plan, 1.5)  # start double support on the right foot
    assert ph.double_support and ph.index == 1
    ph = phase_at(plan, 2.5)  # first single support: right supports, left swings from plan[0] to plan[2]
    assert ph.support == "right" and ph.swing.side == "left" and ph.swing.index == 2
    assert ph.left is plan[0] and ph.swing.progress(2.5) == pytest.approx(0.5 / 0.8)
    ph = phase_at(plan, 2.85)  # double support onto the left foot, which has landed
    assert ph.double_support and ph.left is plan[2]
    ph = phase_at(plan, plan.t_final + 1.0)
    assert ph.double_support and {ph.left, ph.right} == {plan[-1], plan[-2]}
