"""The reference ZMP of a plan made by walker.gait's planner: continuous, still while standing."""

from __future__ import annotations

import numpy as np

from walker.gait import FootstepPlanner, WalkCommand
from walker.lipm.reference import reference_zmp


def test_planned_walk_reference_holds_between_the_feet_then_moves_continuously():
    plan = FootstepPlanner().plan(WalkCommand(speed_x=0.05, step_duration=1.0), t_start=0.5, duration=8.0).footsteps
    dt = 0.01
    ref = reference_zmp(plan, dt)
    stance_end = round(plan[0].t_end / dt)
    mid = 0.5 * (np.array([plan[0].x, plan[0].y]) + np.array([plan[1].x, plan[1].y]))
    assert np.allclose(ref[: stance_end + 1], mid)
    assert not np.allclose(ref[stance_end + 5], mid)  # the weight transfer onto the first support has begun
    # no jumps: the shape moves at most a few cm/s, the double supports 0.1 m in 0.2 s
    assert np.max(np.abs(np.diff(ref, axis=0))) < 0.1 * dt / 0.2 + 1e-9
    # ends between the last two feet
    assert np.allclose(ref[-1], 0.5 * (np.array([plan[-1].x, plan[-1].y]) + np.array([plan[-2].x, plan[-2].y])))
