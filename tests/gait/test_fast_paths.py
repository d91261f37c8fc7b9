"""The per-tick fast paths of the gait package give the bits of the plain definitions they replace.

Each reference below is the code the fast path replaced (phase_at, SwingPhase.progress, FeetTrajectory.poses and
.pose, SwingTrajectory.pose through _evaluate and the checked FootPose constructor); the fast paths must agree
with them bit for bit (values, signs of zeros, nan, types) and raise the same errors, on plans that walk, turn,
step sideways, have no double support, landed early or were shifted, at times on, just before and just after
every boundary, and at nan and infinite times.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import pickle
import struct

import numpy as np
import pytest

from walker.gait import (
    FeetTrajectory,
    FootPose,
    Footstep,
    FootstepPlan,
    GaitPhase,
    SwingPhase,
    SwingTrajectory,
    WalkCommand,
    phase_at,
    plan_walk,
    swing_of,
    swing_phases,
)
from walker.gait.phases import _standing_on

# ------------------------------------------------------------------------------------------ references


def ref_phase_at(plan: FootstepPlan, t: float) -> GaitPhase:
    i = plan.index_at(t)
    step = plan[i]
    swinging = step.t_single <= t < step.t_end
    if t < plan.t_start:
        i, swinging = 0, False
    swing = swing_of(plan, i) if swinging else None
    support = step.side if swing is not None else None
    upto = max(i, 1)
    il, ir = _standing_on(plan, "left", upto), _standing_on(plan, "right", upto)
    return GaitPhase(t, i, support, swing, plan[il], plan[ir], il, ir)


def ref_progress(sw: SwingPhase, t: float) -> float:
    if sw.duration <= 0.0:
        return 1.0
    return min(max((t - sw.t_liftoff) / sw.duration, 0.0), 1.0)


def ref_swing_pose(tr: SwingTrajectory, t: float) -> FootPose:
    if tr.t_contact is not None and t >= tr.t_contact:
        t = tr.t_contact
    pos, _, _ = tr._evaluate(t, derivatives=False)
    return FootPose(*pos)


def ref_poses(feet: FeetTrajectory, t: float, phase: GaitPhase | None = None) -> dict[str, FootPose]:
    ph = phase_at(feet.plan, t) if phase is None else phase
    out = {}
    for side, index in (("left", ph.left_index), ("right", ph.right_index)):
        if ph.swing is not None and ph.swing.side == side:
            out[side] = ref_swing_pose(feet._swing(ph.swing), t)
        elif index in feet._swings:
            out[side] = feet._swings[index].landing_pose
        else:
            out[side] = feet._stance_pose(index)
    return out


# ------------------------------------------------------------------------------------------ helpers


def bits(v):
    """A value's exact identity: its type and, for floats, its IEEE bits (so 0.0 != -0.0 and nan == nan)."""
    if isinstance(v, float):
        return type(v), struct.pack("<d", v)
    return type(v), v


def pose_bits(p: FootPose):
    return tuple(bits(v) for v in (p.x, p.y, p.z, p.yaw))


def outcome(f, *args):
    """f(*args), or the type and message of what it raised."""
    try:
        return "ok", f(*args)
    except Exception as e:
        return "raised", (type(e), str(e))


def times(plan: FootstepPlan) -> list[float]:
    """A grid over the plan and beyond, every footstep boundary and its neighbours, and odd values."""
    ts = list(np.arange(plan.t_start - 0.3, plan.t_final + 0.3, 0.0037).tolist())
    for s in plan:
        for b in (s.t_begin, s.t_single, s.t_end):
            ts += [b, math.nextafter(b, -math.inf), math.nextafter(b, math.inf)]
    return [*ts, math.inf, -math.inf, 0.0, -0.0, 1e300, -1e300]


def plans() -> dict[str, FootstepPlan]:
    fwd = plan_walk(WalkCommand(speed_x=0.05, step_duration=1.0, double_support=0.2), n_steps=6)
    turn = plan_walk(WalkCommand(speed_x=0.03, speed_y=0.03, turn_rate=0.2, step_duration=0.5), n_steps=8)
    side = plan_walk(WalkCommand(speed_y=-0.04, step_duration=0.6), n_steps=5)
    no_ds = plan_walk(WalkCommand(speed_x=0.04, step_duration=0.5, double_support=0.0), n_steps=5)
    sw = swing_phases(fwd)[1]
    early = fwd.landed_early(sw.index, sw.t_liftoff + 0.6 * sw.duration)
    shifted = fwd.shifted(3, 0.02, -0.01)
    # footsteps that join within the plan's 1e-9 s tolerance, not exactly, and a zero-length single support
    ragged = FootstepPlan(
        (
            Footstep("left", 0.0, 0.05, 0.0, 0.0, 1.0, 0.0),
            Footstep("right", 0.0, -0.05, 0.0, 1.0 - 5e-10, 2.0, 0.2),
            Footstep("left", 0.1, 0.05, 3.1, 2.0 + 5e-10, 3.0, 0.3),
            Footstep("right", 0.2, -0.05, -3.1, 3.0, 3.5, 0.5),
            Footstep("left", 0.3, 0.05, 0.0, 3.5 - 1e-10, 4.0, 0.0),
            Footstep("right", 0.3, -0.05, 0.0, 4.0, 4.5, 0.1),
        )
    )
    return {
        "forward": fwd,
        "turn": turn,
        "sideways": side,
        "no double support": no_ds,
        "landed early": early,
        "shifted": shifted,
        "ragged": ragged,
    }


PLANS = plans()


# ------------------------------------------------------------------------------------------ phases


@pytest.mark.parametrize("name", sorted(PLANS))
def test_phase_at_is_the_definition_bit_for_bit(name):
    plan = PLANS[name]
    ts = times(plan)
    ts += [int(plan.t_start), np.float64(plan.t_start + 0.77), np.float64(plan.t_final)]
    for t in ts:
        new, ref = phase_at(plan, t), ref_phase_at(plan, t)
        assert new == ref and new.t is t
        assert list(vars(new)) == list(vars(ref))  # field order, as the dataclass __init__ writes them
        assert all(
            getattr(new, f.name) is getattr(ref, f.name) for f in dataclasses.fields(GaitPhase)[1:] if f.name != "swing"
        )
        assert hash(new) == hash(ref) and repr(new) == repr(ref)
    nan = phase_at(plan, math.nan)
    assert math.isnan(nan.t) and vars(nan) | {"t": 0} == vars(ref_phase_at(plan, math.nan)) | {"t": 0}


def test_phase_at_keeps_the_errors_of_the_definition():
    bad = FootstepPlan(
        (
            Footstep("left", 0.0, 0.05, 0.0, 0.0, 1.0),
            Footstep("right", 0.0, -0.05, 0.0, 1.0, 2.0, 0.2),
            Footstep("right", 0.1, -0.05, 0.0, 2.0, 3.0, 0.2),
        )
    )
    for t in (0.5, 1.1, 1.5):
        assert outcome(phase_at, bad, t) == outcome(ref_phase_at, bad, t)
    lefts = FootstepPlan((Footstep("left", 0.0, 0.0, 0.0, 0.0, 1.0), Footstep("left", 0.0, 0.1, 0.0, 1.0, 2.0)))
    assert outcome(phase_at, lefts, 0.5)[0] == "raised"
    assert outcome(phase_at, lefts, 0.5) == outcome(ref_phase_at, lefts, 0.5)


def test_a_fast_built_phase_is_a_gait_phase():
    plan = PLANS["forward"]
    sw = swing_phases(plan)[1]
    t = sw.t_liftoff + 0.25
    new, ref = phase_at(plan, t), ref_phase_at(plan, t)
    assert type(new) is GaitPhase and new.swing == sw and not new.double_support
    with pytest.raises(dataclasses.FrozenInstanceError):
        new.t = 0.0  # type: ignore[misc]
    assert pickle.loads(pickle.dumps(new)) == ref and copy.deepcopy(new) == ref
    assert dataclasses.replace(new, t=0.0) == dataclasses.replace(ref, t=0.0)
    assert dataclasses.asdict(new) == dataclasses.asdict(ref)


def test_progress_is_the_clamped_ratio_bit_for_bit():
    plan = PLANS["turn"]
    zero = SwingPhase("left", 2, 1.0, 1.0, plan[0], plan[2])
    backwards = SwingPhase("left", 2, 1.0, 0.5, plan[0], plan[2])
    for sw in (*swing_phases(plan), zero, backwards):
        for t in [*times(plan), math.nan, sw.t_liftoff, sw.t_touchdown, np.float64(sw.t_liftoff + 0.1), 3]:
            new, ref = sw.progress(t), ref_progress(sw, t)
            assert bits(new) == bits(ref), (sw, t)
    # the clamps keep a -0.0 (t - t_liftoff = -0.0 - 0.0) and a numpy scalar at the bounds as min/max do
    at0 = SwingPhase("left", 2, 0.0, 1.0, plan[0], plan[2])
    for t in (-0.0, 0.0, np.float64(0.0), np.float64(-0.0), np.float64(1.0), np.float64(2.0), np.float64(-1.0)):
        assert bits(at0.progress(t)) == bits(ref_progress(at0, t)), t
    assert bits(at0.progress(-0.0)) == (float, struct.pack("<d", -0.0))


# ------------------------------------------------------------------------------------------ swing poses


def trajectories() -> list[SwingTrajectory]:
    a, b = FootPose(0.0, 0.05, 0.0, 3.0), FootPose(0.10, 0.06, 0.01, -3.0)  # the yaw wraps
    tr = SwingTrajectory(a, b, 1.0, 1.8, 0.03)
    once = tr.retargeted(1.3, FootPose(0.13, 0.04, 0.0, -2.9))
    twice = once.retargeted(1.5, FootPose(0.12, 0.05, 0.0, -3.1))
    early = tr.retargeted(0.2, FootPose(0.11, 0.06, 0.0, 0.0))  # clamped to lift-off
    ints = SwingTrajectory(FootPose(0, 0, 0, 0), FootPose(1, np.float64(0.5), 0, 1), 0, 2, 0)
    return [tr, once, twice, early, twice.touched_down(1.6), tr.touched_down(1.2), ints]


@pytest.mark.parametrize("k", range(len(trajectories())))
def test_swing_pose_is_the_evaluated_pose_bit_for_bit(k):
    tr = trajectories()[k]
    ts = np.linspace(tr.t_liftoff - 0.2, tr.t_touchdown + 0.2, 997).tolist()
    ts += [tr.t_liftoff, tr.t_touchdown, math.nextafter(tr.t_liftoff, 9), math.nextafter(tr.t_touchdown, -9)]
    ts += [c.t_from for c in tr.corrections] + [math.inf, -math.inf, np.float64(tr.t_liftoff + 0.3)]
    for t in ts:
        new, ref = tr.pose(t), ref_swing_pose(tr, t)
        assert pose_bits(new) == pose_bits(ref) and new == ref, t
        assert [bits(v) for v in tr._position(t)] == [bits(v) for v in tr._evaluate(t, derivatives=False)[0]]
    if tr.t_contact is None:
        assert outcome(tr.pose, math.nan) == outcome(ref_swing_pose, tr, math.nan)
        assert outcome(tr.pose, math.nan)[0] == "raised"


def test_a_swing_pose_that_is_not_finite_raises_the_checked_error():
    # p1 - p0 overflows: the poses in the air are inf or nan, which FootPose refuses
    huge = SwingTrajectory(FootPose(-1e308, 0.0), FootPose(1e308, 0.0), 0.0, 1.0)
    for t in (0.25, 0.5):
        assert outcome(huge.pose, t)[0] == "raised"
        assert outcome(huge.pose, t) == outcome(ref_swing_pose, huge, t)
    # finite coordinates whose sum overflows take the checked constructor, and pass
    big = SwingTrajectory(FootPose(1.5e308, 1.5e308), FootPose(1.5e308, 1.5e308), 0.0, 1.0)
    assert pose_bits(big.pose(0.5)) == pose_bits(ref_swing_pose(big, 0.5))


def test_the_cached_swing_terms_follow_retargets_touch_downs_and_pickling():
    tr = trajectories()[0]
    tr.pose(1.2)  # fills the cache
    moved = tr.retargeted(1.3, FootPose(0.2, 0.0, 0.0, 0.0))
    for t in (1.4, 1.7):
        assert pose_bits(moved.pose(t)) == pose_bits(ref_swing_pose(moved, t)) and moved.pose(t) != tr.pose(t)
    back = pickle.loads(pickle.dumps(moved))
    assert pose_bits(back.pose(1.6)) == pose_bits(ref_swing_pose(moved, 1.6))
    assert pose_bits(moved.landing_pose) == pose_bits(moved.target)
    landed = moved.touched_down(1.5)
    assert pose_bits(landed.landing_pose) == pose_bits(ref_swing_pose(moved, 1.5))


def test_a_fast_built_foot_pose_is_a_foot_pose():
    new, ref = FootPose._finite(0.1, -0.0, 0.0, 3.0), FootPose(0.1, -0.0, 0.0, 3.0)
    assert type(new) is FootPose and new == ref and hash(new) == hash(ref) and repr(new) == repr(ref)
    assert list(vars(new)) == list(vars(ref)) and pose_bits(new) == pose_bits(ref)
    with pytest.raises(dataclasses.FrozenInstanceError, match="cannot assign to field 'x'"):
        new.x = 1.0  # type: ignore[misc]
    assert pickle.loads(pickle.dumps(new)) == ref and copy.copy(new) == ref and copy.deepcopy(new) == ref
    assert dataclasses.replace(new, z=0.5) == FootPose(0.1, -0.0, 0.5, 3.0)
    assert np.array_equal(new.array(), ref.array()) and dataclasses.astuple(new) == dataclasses.astuple(ref)


# ------------------------------------------------------------------------------------------ both feet


def check_feet(feet: FeetTrajectory, ts) -> None:
    for t in ts:
        ph = phase_at(feet.plan, t)
        for phase in (None, ph):
            new, ref = feet.poses(t, phase), ref_poses(feet, t, phase)
            assert list(new) == ["left", "right"]
            assert {s: pose_bits(p) for s, p in new.items()} == {s: pose_bits(p) for s, p in ref.items()}, t
            for side in ("left", "right"):
                one = feet.pose(side, t, phase)  # type: ignore[arg-type]
                assert pose_bits(one) == pose_bits(ref[side])
                if ph.swing is None or ph.swing.side != side:
                    assert one is ref[side]  # a standing foot keeps its very pose object


@pytest.mark.parametrize("name", sorted(PLANS))
def test_feet_poses_are_the_definition_bit_for_bit(name):
    plan = PLANS[name]
    check_feet(FeetTrajectory(plan, height=0.025, ground_z=0.01), times(plan))


def test_feet_poses_through_a_lunge_and_an_early_touch_down():
    plan = PLANS["forward"]
    feet = FeetTrajectory(plan)
    swings = swing_phases(plan)
    check_feet(feet, np.arange(plan.t_start, swings[1].t_liftoff + 0.3, 0.01).tolist())
    t = swings[1].t_liftoff + 0.3
    lunged = plan.shifted(swings[1].index, 0.03, -0.02)
    feet.replan(lunged, t)
    check_feet(feet, np.arange(t, swings[2].t_liftoff + 0.4, 0.0071).tolist())
    t = swings[2].t_liftoff + 0.6 * swings[2].duration
    feet.touch_down(swings[2].side, t)
    check_feet(feet, [*np.arange(t - 0.1, lunged.t_final + 0.3, 0.0071).tolist(), math.nan, math.inf])


def test_feet_poses_keep_the_errors_of_the_definition():
    plan = PLANS["forward"]
    sw = swing_phases(plan)[0]
    feet = FeetTrajectory(plan, ground_z=math.nan)
    for t in (plan.t_start + 0.1, sw.t_liftoff + 0.1):
        assert outcome(feet.poses, t)[0] == "raised"
        assert outcome(feet.poses, t) == outcome(ref_poses, feet, t)
