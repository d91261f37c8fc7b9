"""Gait: walking commands, footstep planning, gait phases and swing-foot trajectories (numpy only)."""

from walker.gait.body_path import BodyPath, Twist, integrate_twist
from walker.gait.command import NAO_LIMITS, WalkCommand, WalkLimits
from walker.gait.feet import FeetTrajectory
from walker.gait.footsteps import SIDES, Footstep, FootstepPlan, Side, other_side
from walker.gait.phases import GaitPhase, SwingPhase, phase_at, swing_of, swing_phases
from walker.gait.planner import FootstepPlanner, WalkPlan, plan_walk
from walker.gait.swing import FootPose, SwingState, SwingTrajectory

__all__ = [
    "NAO_LIMITS",
    "SIDES",
    "BodyPath",
    "FeetTrajectory",
    "FootPose",
    "Footstep",
    "FootstepPlan",
    "FootstepPlanner",
    "GaitPhase",
    "Side",
    "SwingPhase",
    "SwingState",
    "SwingTrajectory",
    "Twist",
    "WalkCommand",
    "WalkLimits",
    "WalkPlan",
    "integrate_twist",
    "other_side",
    "phase_at",
    "plan_walk",
    "swing_of",
    "swing_phases",
]
