"""Swing-foot trajectories: boundary conditions, bounds, derivatives, retargeting, early touch-down."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from walker.errors import ConfigError
from walker.gait import FootPose, SwingTrajectory
from walker.gait.swing import bump, min_jerk

START = FootPose(0.0, 0.05, 0.0, 0.1)
TARGET = FootPose(0.10, 0.06, 0.0, 0.3)


def traj(**kw):
    return SwingTrajectory(START, TARGET, 1.0, 1.8, height=kw.pop("height", 0.02), **kw)


def fd(f, t, h=1e-6):
    return (f(t + h) - f(t - h)) / (2 * h)


def test_shape_functions_have_their_boundary_values_and_derivatives():
    assert min_jerk(0.0) == (0.0, 0.0, 0.0) and min_jerk(1.0) == (1.0, 0.0, 0.0)
    assert bump(0.5)[0] == 1.0 and bump(0.5)[1] == 0.0
    for s in np.linspace(0.05, 0.95, 7):
        for f in (min_jerk, bump):
            _v, d, dd = f(s)
            assert d == pytest.approx(fd(lambda u, f=f: f(u)[0], s), abs=1e-7)
            assert dd == pytest.approx(fd(lambda u, f=f: f(u)[1], s), abs=1e-6)
    # the first derivative vanishes like s^2 and the second like s at both ends (smooth lift-off / touch-down)
    for f in (min_jerk, bump):
        for e in (1e-3, 1e-5):
            for s in (e, 1 - e):
                _, d, dd = f(s)
                assert abs(d) <= 200 * e * e and abs(dd) <= 400 * e


def test_lift_off_and_touch_down_at_rest_with_the_right_poses():
    tr = traj()
    a, b = tr.state(1.0), tr.state(1.8)
    assert a.pose == START and np.allclose(b.pose.array(), TARGET.array(), atol=1e-15)
    for st in (a, b, tr.state(0.0), tr.state(5.0)):
        assert np.all(st.velocity == 0.0) and np.all(st.acceleration == 0.0)
    # just inside the swing the velocity is still tiny (zero acceleration, not only zero velocity)
    assert np.max(np.abs(tr.state(1.0 + 1e-4).velocity)) < 1e-6
    assert np.max(np.abs(tr.state(1.8 - 1e-4).velocity)) < 1e-6


def test_height_stays_between_ground_and_apex_with_the_apex_at_mid_swing():
    for h in (0.0, 0.01, 0.035):
        tr = traj(height=h)
        z = np.array([tr.pose(t).z for t in np.linspace(0.9, 1.9, 2001)])
        assert z.min() >= 0.0 and z.max() <= h + 1e-15
        assert tr.pose(1.4).z == pytest.approx(h)


def test_velocity_and_acceleration_are_the_derivatives_of_the_pose():
    tr = traj().retargeted(1.3, FootPose(0.12, 0.03, 0.0, 0.2))
    for t in np.linspace(1.02, 1.78, 9):
        st = tr.state(t)
        assert np.allclose(st.velocity, fd(lambda u: tr.pose(u).array(), t), atol=1e-7)
        assert np.allclose(st.acceleration, fd(lambda u: tr.state(u).velocity, t), atol=1e-5)


def test_yaw_turns_the_short_way_round():
    tr = SwingTrajectory(FootPose(0, 0, 0, 3.1), FootPose(0, 0, 0, -3.1), 0.0, 1.0)
    yaws = [tr.pose(t).yaw for t in np.linspace(0, 1, 11)]
    assert np.all(np.diff(yaws) >= 0) and yaws[-1] == pytest.approx(3.1 + (2 * math.pi - 6.2))


def test_retarget_is_continuous_in_position_velocity_and_acceleration():
    tr = traj()
    new = FootPose(0.13, 0.02, 0.0, 0.25)
    for t_r in (0.5, 1.0, 1.2, 1.55, 1.79):
        rt = tr.retargeted(t_r, new)
        a, b = tr.state(t_r), rt.state(t_r)
        assert np.allclose(a.pose.array(), b.pose.array(), atol=1e-15)
        assert np.allclose(a.velocity, b.velocity, atol=1e-15)
        assert np.allclose(a.acceleration, b.acceleration, atol=1e-12)
        end = rt.state(1.8)
        assert np.allclose(end.pose.array(), new.array(), atol=1e-14) and np.all(end.velocity == 0.0)
        # on flat ground a retarget does not change the height profile
        for t in np.linspace(1.0, 1.8, 17):
            assert rt.pose(t).z == pytest.approx(tr.pose(t).z, abs=1e-15)
    # retargets compose: two in a row end at the last target, continuous at each retarget time
    rt2 = tr.retargeted(1.2, new).retargeted(1.5, TARGET)
    assert np.allclose(rt2.state(1.8).pose.array(), TARGET.array(), atol=1e-14)
    once = tr.retargeted(1.2, new)
    assert np.allclose(once.state(1.5).velocity, rt2.state(1.5).velocity, atol=1e-15)
    # retargeting to the current target changes nothing
    same = tr.retargeted(1.3, TARGET)
    assert all(np.allclose(same.pose(t).array(), tr.pose(t).array(), atol=1e-15) for t in (1.4, 1.7))


def test_early_touch_down_stops_the_descent_with_the_sole_parallel():
    tr = traj(height=0.03)
    t_c = 1.65  # descending, above the ground
    assert tr.is_descending(t_c) and not tr.is_descending(1.2)
    z_c = tr.pose(t_c).z
    assert 0.0 < z_c < 0.03 and tr.state(t_c).velocity[2] < 0.0
    td = tr.touched_down(t_c)
    assert td.landed and td.landing_pose == tr.pose(t_c)
    for t in (t_c, 1.7, 1.8, 3.0):
        st = td.state(t)
        assert st.pose == tr.pose(t_c)  # held: no further descent, no sliding
        assert np.all(st.velocity == 0.0)
    # before the contact the trajectory is unchanged
    assert td.pose(1.5) == tr.pose(1.5)
    assert td.touched_down(1.75).t_contact == t_c
    with pytest.raises(ConfigError, match=r"touched down early at t = 1\.65 s"):
        td.retargeted(1.7, TARGET)


def test_bad_arguments_are_rejected_with_their_ranges():
    with pytest.raises(ConfigError, match=r"retarget time t = 1.8 s must be before the touch-down at 1.8 s"):
        traj().retargeted(1.8, TARGET)
    with pytest.raises(ConfigError, match=r"SwingTrajectory.height = -0.01 m is out of range"):
        traj(height=-0.01)
    with pytest.raises(ConfigError, match=r"t_touchdown = 1.0 s is out of range; valid range is \(1, inf\) s"):
        SwingTrajectory(START, TARGET, 1.0, 1.0)
    with pytest.raises(ConfigError, match="FootPose must be finite"):
        FootPose(float("nan"), 0.0)


def _numpy_state(tr: SwingTrajectory, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """p(t) and its derivatives with numpy on 4-vectors (the plain form of the float fast path)."""
    if tr.t_contact is not None and t >= tr.t_contact:
        pos, _, _ = _numpy_state(dataclasses.replace(tr, t_contact=None), tr.t_contact)
        return pos, np.zeros(4), np.zeros(4)
    T = tr.duration
    s = (t - tr.t_liftoff) / T
    p0 = tr.start.array()
    d = tr._target0.array() - p0
    d[3] = (d[3] + math.pi) % (2.0 * math.pi) - math.pi
    sg, dsg, ddsg = min_jerk(s)
    b, db, ddb = bump(s)
    pos, vel, acc = p0 + d * sg, d * dsg / T, d * ddsg / (T * T)
    pos[2] += tr.height * b
    vel[2] += tr.height * db / T
    acc[2] += tr.height * ddb / (T * T)
    for c in tr.corrections:
        Tc = tr.t_touchdown - c.t_from
        sg, dsg, ddsg = min_jerk((t - c.t_from) / Tc)
        pos += c.delta * sg
        vel += c.delta * dsg / Tc
        acc += c.delta * ddsg / (Tc * Tc)
    return pos, vel, acc


def test_float_evaluation_equals_numpy_bit_for_bit():
    wrapping = SwingTrajectory(FootPose(0.0, 0.05, 0.0, 3.0), FootPose(0.1, 0.06, 0.0, -3.0), 1.0, 1.8)
    retargeted = traj().retargeted(1.2, FootPose(0.13, 0.02, 0.0, 0.25)).retargeted(1.5, TARGET)
    landed = retargeted.touched_down(1.6)
    for tr in (traj(), wrapping, retargeted, landed):
        for t in np.linspace(0.9, 1.9, 101):
            pos, vel, acc = _numpy_state(tr, float(t))
            st = tr.state(float(t))
            assert np.array_equal(st.pose.array(), pos) and np.array_equal(tr.pose(float(t)).array(), pos)
            assert np.array_equal(st.velocity, vel) and np.array_equal(st.acceleration, acc)
