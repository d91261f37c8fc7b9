"""Gait: footstep plans, reference ZMP shapes and swing-foot trajectories (numpy only)."""

from walker.gait.footsteps import Footstep, FootstepPlan, Side

__all__ = ["Footstep", "FootstepPlan", "Side"]
