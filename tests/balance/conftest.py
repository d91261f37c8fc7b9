"""Shared builders for the balance tests: straight-walk footstep plans."""

from __future__ import annotations

import math

import pytest

from walker.gait.footsteps import Footstep, FootstepPlan


def straight_walk(n_steps: int, *, step_length: float = 0.04, width: float = 0.10, step_time: float = 0.5,
                  double_support: float = 0.1, first_side: str = "right", yaw: float = 0.0,
                  t0: float = 0.0) -> FootstepPlan:
    """Two standing feet, then ``n_steps`` alternating steps of ``step_length`` along heading ``yaw``.

    Footstep 0 (side ``first_side``) is the first support, footstep 1 the other standing foot; every later
    footstep advances ``step_length`` along the heading and sits ``width / 2`` to its side of the centre line.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    steps = []
    side = first_side
    for i in range(n_steps + 2):
        along = max(0, i - 1) * step_length
        lat = width / 2 if side == "left" else -width / 2
        x, y = c * along - s * lat, s * along + c * lat
        ds = 0.0 if i == 0 else double_support
        steps.append(Footstep(side, x, y, yaw, t0 + i * step_time, t0 + (i + 1) * step_time, ds))
        side = "left" if side == "right" else "right"
    return FootstepPlan.of(steps)


@pytest.fixture
def walk():
    return straight_walk
