"""Reference ZMP from footstep plans (arbitrary shapes and yaw) and lunges applied to plans."""

from __future__ import annotations

import numpy as np
import pytest

from walker.errors import ConfigError
from walker.gait import Footstep, FootstepPlan
from walker.lipm import Lunge, LungeShare, simulate_observed_walk
from walker.lipm.paper_examples import walk_plan
from walker.lipm.reference import ZmpShape, footstep_for_frame, reference_zmp, shifted_plan

DT = 0.01


def _plan(yaw=0.0, ds=0.1):
    return FootstepPlan.of(
        [
            Footstep("right", 0.0, -0.05, 0.0, 0.0, 0.5, 0.5),
            Footstep("left", 0.0, 0.05, 0.0, 0.5, 1.0, ds),
            Footstep("right", 0.05, -0.05, yaw, 1.0, 1.5, ds),
            Footstep("left", 0.10, 0.05, yaw, 1.5, 2.0, ds),
        ]
    )


def test_heel_to_toe_at_constant_speed_and_linear_transfer():
    shape = ZmpShape(((-0.01, 0.01), (0.03, 0.01)))  # 1 cm inward of the sole centre line
    ref = reference_zmp(_plan(), DT, shape, t_end=2.5)
    # single support on footstep 1 (left, 0.6 .. 1.0 s): y = 0.05 - 0.01, x from -0.01 to 0.03 linearly
    k = np.arange(60, 101)
    assert np.allclose(ref[k, 1], 0.04, atol=1e-12)
    assert np.allclose(ref[k, 0], -0.01 + 0.04 * (k - 60) / 40, atol=1e-12)
    # double support onto footstep 2 (right, 1.0 .. 1.1 s): straight line from the left toe to the right heel
    k = np.arange(100, 111)
    start, end = np.array([0.03, 0.04]), np.array([0.05 - 0.01, -0.04])
    assert np.allclose(ref[k], start + np.outer((k - 100) / 10, end - start), atol=1e-12)
    # start and end between the standing feet
    assert np.allclose(ref[0], [0.0, 0.0]) and np.allclose(ref[-1], [0.05 + 0.05, 0.0] - np.array([0.025, 0]))


def test_shape_turns_with_the_foot():
    shape = ZmpShape(((-0.01, 0.0), (0.03, 0.0)))
    yaw = np.pi / 2
    ref = reference_zmp(_plan(yaw=yaw), DT, shape, t_end=2.0)
    # footstep 2 faces +y: its heel-to-toe path runs along +y through its position (0.05, -0.05)
    k = np.arange(110, 151)
    assert np.allclose(ref[k, 0], 0.05, atol=1e-12)
    assert np.allclose(ref[k, 1], -0.05 - 0.01 + 0.04 * (k - 110) / 40, atol=1e-12)


def test_no_double_support_jumps_onto_the_new_foot():
    ref = reference_zmp(_plan(ds=0.0), DT, ZmpShape(((0.0, 0.0),)), t_end=2.0)
    assert np.allclose(ref[99:101, 1], [0.05, -0.05])  # footstep 2 takes over at 1.0 s exactly


def test_shape_validation():
    with pytest.raises(ConfigError, match=r"ZmpShape.points must be a sequence of \(x, y\) pairs, got shape \(3,\)"):
        ZmpShape((0.0, 0.1, 0.2))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"ZmpShape\.points must be finite"):
        ZmpShape(((0.0, np.nan),))
    with pytest.raises(ConfigError, match=r"reference_zmp.dt = 0 s is out of range"):
        reference_zmp(_plan(), 0)


def test_lunge_shares_shift_the_footsteps_from_the_lunge_step(lipm, gains, L, walk_ref):
    c = np.zeros_like(walk_ref)
    c[170] = -0.005
    log = simulate_observed_walk(lipm, gains, L, walk_ref, c, np.zeros_like(c), [Lunge(195, 0.8), Lunge(230, 0.2)])
    plan = walk_plan()
    moved, notes = shifted_plan(plan, log.shares, lipm.dt, planes=("y",))
    assert notes == []
    i1, i2 = footstep_for_frame(plan, 195, lipm.dt), footstep_for_frame(plan, 230, lipm.dt)
    assert plan[i1].t_begin == pytest.approx(1.95) and plan[i2].t_begin == pytest.approx(2.3)
    m1, m2 = log.lunge_offsets[:, 0]
    dy = np.array([b.y - a.y for a, b in zip(plan, moved, strict=True)])
    assert np.all(dy[:i1] == 0)
    assert np.allclose(dy[i1:i2], m1) and np.allclose(dy[i2:], m1 + m2)
    assert all(a.x == b.x for a, b in zip(plan, moved, strict=True))
    late = LungeShare(400, 1, 500, 500, 100, 1.0, np.array([0.01]), "")
    assert shifted_plan(plan, [late], lipm.dt, planes=("y",))[1][0].startswith("share of the error at frame 400")
