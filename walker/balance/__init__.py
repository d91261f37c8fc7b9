"""Balance strategies that adjust footsteps, and the pattern generators that choose them.

* :mod:`walker.balance.limits`: kinematic step limits (clip, carry, no crossing) and trigger thresholds,
  shared by every step-adjusting strategy;
* :mod:`walker.balance.dcm`: DCM reference of a footstep plan, exact LIPM propagation;
* :mod:`walker.balance.capture_point`: closed-form capture-point step adjustment;
* :mod:`walker.balance.mpc` (running) and :mod:`walker.balance.mpc_qp` (building): Herdt-style linear
  MPC with footsteps as QP variables;
* :mod:`walker.balance.base`: the interface (``StepAdjuster``, ``PatternGenerator``) and the registry;
* :mod:`walker.balance.lipm_testbed`: LIPM push-recovery harness (``python -m walker.balance.lipm_testbed``);
* :mod:`walker.balance.bench`: control-tick cost per strategy (``python -m walker.balance.bench``).
"""

from walker.balance.base import (
    ADJUSTERS,
    LipmEstimate,
    NoAdjustment,
    PatternGenerator,
    PatternOutput,
    StepAdjuster,
    make_adjuster,
)
from walker.balance.limits import StepAdjustment, StepLimits, StepModification, TriggerThreshold, distribute

__all__ = [
    "ADJUSTERS",
    "LipmEstimate",
    "NoAdjustment",
    "PatternGenerator",
    "PatternOutput",
    "StepAdjuster",
    "StepAdjustment",
    "StepLimits",
    "StepModification",
    "TriggerThreshold",
    "distribute",
    "make_adjuster",
]
