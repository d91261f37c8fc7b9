"""Both feet along a plan: continuity, lunges (replanning mid-swing) and early touch-downs."""

from __future__ import annotations

import numpy as np
import pytest

from walker.errors import ConfigError
from walker.gait import FeetTrajectory, FootPose, WalkCommand, phase_at, plan_walk, swing_phases


@pytest.fixture()
def plan():
    return plan_walk(WalkCommand(speed_x=0.05, step_duration=1.0, double_support=0.2), n_steps=4)


def sample(feet, t0, t1, dt=1e-3):
    ts = np.arange(t0, t1, dt)
    return ts, {s: np.array([feet.poses(t)[s].array() for t in ts]) for s in ("left", "right")}


def test_feet_stand_on_their_footsteps_and_swing_continuously(plan):
    feet = FeetTrajectory(plan, height=0.02)
    _ts, P = sample(feet, -0.5, plan.t_final + 0.5)
    for s in ("left", "right"):
        # no jumps: per 1 ms step at most the peak min-jerk speed 1.875 stride / duration (0.1 m in 0.8 s)
        assert np.max(np.abs(np.diff(P[s], axis=0))) < 1.875 * 0.1 / 0.8 * 1e-3 * 1.001
        assert P[s][:, 2].min() >= 0.0 and P[s][:, 2].max() <= 0.02 + 1e-15
    # outside the swings each foot is exactly on a footstep of its side
    for sw in swing_phases(plan):
        mid = 0.5 * (sw.t_liftoff + sw.t_touchdown)
        assert feet.poses(mid)[sw.side].z == pytest.approx(0.02)
        other = "right" if sw.side == "left" else "left"
        st = feet.states(mid)[other]
        assert np.all(st.velocity == 0) and st.pose.z == 0.0
    final = feet.poses(plan.t_final + 1.0)
    assert final["left"] == FootPose.of(plan[-1] if plan[-1].side == "left" else plan[-2])


def test_a_lunge_mid_swing_retargets_smoothly_and_moves_later_steps(plan):
    feet = FeetTrajectory(plan)
    sw = swing_phases(plan)[1]
    t = sw.t_liftoff + 0.3 * sw.duration
    before = feet.states(t)[sw.side]
    lunged = plan.shifted(sw.index, 0.03, -0.02)
    feet.replan(lunged, t)
    after = feet.states(t)[sw.side]
    assert np.allclose(before.pose.array(), after.pose.array(), atol=1e-15)
    assert np.allclose(before.velocity, after.velocity, atol=1e-15)
    landed = feet.poses(sw.t_touchdown + 0.01)[sw.side]
    assert landed.x == pytest.approx(plan[sw.index].x + 0.03) and landed.y == pytest.approx(plan[sw.index].y - 0.02)
    # the next swing (other foot) goes to its shifted footstep too
    nxt = swing_phases(lunged)[2]
    assert feet.poses(nxt.t_touchdown + 0.01)[nxt.side].x == pytest.approx(plan[nxt.index].x + 0.03)
    with pytest.raises(ConfigError, match="changes the timing of the swing in progress"):
        feet.replan(plan_walk(WalkCommand(speed_x=0.05, step_duration=0.8), n_steps=4), t)


def test_early_touch_down_freezes_the_foot_and_the_next_swing_starts_there(plan):
    feet = FeetTrajectory(plan, height=0.03)
    sw = swing_phases(plan)[0]
    t_c = sw.t_liftoff + 0.8 * sw.duration
    z_c = feet.poses(t_c)[sw.side].z
    assert z_c > 0.0
    assert feet.touch_down("right" if sw.side == "left" else "left", t_c) is None  # not the swinging foot
    side, tr = feet.swinging(t_c)
    assert side == sw.side and tr.is_descending(t_c) and feet.swinging(sw.t_touchdown + 0.05) is None
    pose = feet.touch_down(sw.side, t_c)
    assert pose is not None and pose.z == pytest.approx(z_c)
    for t in (t_c + 0.01, sw.t_touchdown, sw.t_touchdown + 0.5):
        st = feet.states(t)[sw.side]
        assert st.pose == pose and np.all(st.velocity == 0)
    later = [s for s in swing_phases(plan) if s.side == sw.side][1]
    assert feet.poses(later.t_liftoff)[sw.side] == pose
    assert feet.poses(later.t_liftoff + 1e-3)[sw.side].x == pytest.approx(pose.x, abs=1e-6)


def test_moved_footsteps_equal_a_validated_rebuild_and_reject_non_finite_shifts(plan):
    from dataclasses import replace

    for step in plan:
        moved = step.moved(0.013, -0.027)
        assert moved == replace(step, x=step.x + 0.013, y=step.y - 0.027) and type(moved) is type(step)
        assert hash(moved) == hash(replace(step, x=step.x + 0.013, y=step.y - 0.027))
        assert moved.t_single == step.t_single
    with pytest.raises(ConfigError, match="Footstep.x must be finite"):
        plan[2].moved(float("nan"), 0.0)
    with pytest.raises(ConfigError, match="Footstep.y must be finite"):
        plan.shifted(2, 0.0, float("inf"))


def test_poses_are_the_poses_of_states_after_lunges_and_touch_downs(plan):
    # poses() is the pose-only fast path of states(); phase_at memoises per plan: same answers on every call
    feet = FeetTrajectory(plan, height=0.03)
    swings = swing_phases(plan)
    feet.replan(plan.shifted(swings[1].index, 0.02, -0.01), swings[1].t_liftoff + 0.2)
    feet.touch_down(swings[2].side, swings[2].t_liftoff + 0.7 * swings[2].duration)
    for t in np.arange(-0.2, plan.t_final + 0.2, 0.01):
        for _ in range(2):
            states = feet.states(float(t))
            assert feet.poses(float(t)) == {s: st.pose for s, st in states.items()}
        # a caller's phase of the same plan and time gives the same poses, and pose() one side of them
        assert feet.poses(float(t), phase=phase_at(feet.plan, float(t))) == feet.poses(float(t))
        for side in ("left", "right"):
            assert feet.pose(side, float(t)) == feet.poses(float(t))[side]


def test_stance_poses_built_once_per_plan_equal_fresh_ones(plan):
    feet = FeetTrajectory(plan, height=0.03)

    def fresh(p):
        return [FootPose.of(p[i], feet.ground_z) for i in range(len(p))]

    assert [feet._stance_pose(i) for i in range(len(plan))] * 2 == fresh(plan) * 2
    swing = swing_phases(plan)[1]
    moved = plan.shifted(swing.index, 0.02, -0.01)
    feet.replan(moved, swing.t_liftoff + 0.1)
    assert [feet._stance_pose(i) for i in range(len(moved))] == fresh(moved) != fresh(plan)
    feet.ground_z = 0.01
    assert [feet._stance_pose(i) for i in range(len(moved))] == fresh(moved)


def test_a_landed_early_plan_begins_the_support_at_the_touch_down_and_keeps_later_timing(plan):
    sw = swing_phases(plan)[1]
    i, t_c = sw.index, sw.t_liftoff + 0.8 * sw.duration
    early = plan.landed_early(i, t_c)
    assert early[i - 1].t_end == early[i].t_begin == t_c
    assert early[i].t_single == pytest.approx(plan[i].t_single, abs=1e-12)
    assert early[i].double_support == pytest.approx(plan[i].double_support + (plan[i].t_begin - t_c))
    for j, (a, b) in enumerate(zip(early, plan, strict=True)):
        assert (a.side, a.x, a.y, a.yaw) == (b.side, b.x, b.y, b.yaw)
        if j not in (i - 1, i):
            assert a == b
    assert phase_at(early, t_c + 1e-3).support is None  # double support from the touch-down on
    assert phase_at(plan, t_c + 1e-3).swing is not None
    with pytest.raises(ConfigError, match=r"landed_early: t = .*valid range is \[.*\) s"):
        plan.landed_early(i, plan[i].t_begin)
    with pytest.raises(ConfigError, match=r"landed_early: t = .*valid range"):
        plan.landed_early(i, plan[i - 1].t_single - 0.01)
    with pytest.raises(ConfigError, match=r"landed_early: index = 0; valid range is \[1, "):
        plan.landed_early(0, 0.1)
    # the window landed_early accepts, and the margin before the planned landing that a caller may leave out
    assert plan.can_land_early(i, t_c) and plan.can_land_early(i, plan[i - 1].t_single)
    assert not plan.can_land_early(i, plan[i].t_begin) and not plan.can_land_early(i, plan[i - 1].t_single - 0.01)
    assert plan.can_land_early(i, plan[i].t_begin - 2e-9, margin=1e-9)
    assert not plan.can_land_early(i, plan[i].t_begin - 0.5e-9, margin=1e-9)
    assert not plan.can_land_early(0, 0.1) and not plan.can_land_early(len(plan), t_c)


def test_replan_retimes_a_swing_only_once_it_has_touched_down(plan):
    feet = FeetTrajectory(plan, height=0.03)
    sw = swing_phases(plan)[1]
    t_c = sw.t_liftoff + 0.8 * sw.duration
    early = plan.landed_early(sw.index, t_c + 0.01)
    feet.poses(t_c)  # the swing has started
    with pytest.raises(ConfigError, match="changes the timing of the swing in progress"):
        feet.replan(early, t_c)
    pose = feet.touch_down(sw.side, t_c)
    feet.replan(early, t_c)
    assert feet.plan is early
    for t in (t_c + 0.02, sw.t_touchdown, sw.t_touchdown + 0.1):
        st = feet.states(t)[sw.side]
        assert st.pose == pose and np.all(st.velocity == 0)
