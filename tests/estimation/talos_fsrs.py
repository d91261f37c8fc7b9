"""Shared test helpers: talos from example-robot-data with synthetic FSR frames on its soles."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from walker.interfaces import FSR_ORDER
from walker.kinematics import example_robot


def talos_with_fsrs(fsr_xy: dict[str, tuple[float, float]], name: str = "{side}_fsr_{fsr}"):
    """(example robot, a copy of its model with one frame per FSR at ``fsr_xy`` in each sole frame)."""
    ex = example_robot("talos")
    model = ex.kinematics.model.copy()
    for side, sole in (("left", ex.left_sole), ("right", ex.right_sole)):
        f = model.frames[model.getFrameId(sole)]
        for fsr in FSR_ORDER:
            M = f.placement * pin.SE3(np.eye(3), np.array([*fsr_xy[fsr], 0.0]))
            model.addFrame(
                pin.Frame(
                    name.format(side=side, fsr=fsr), f.parentJoint, model.getFrameId(sole), M, pin.FrameType.OP_FRAME
                )
            )
    return ex, model
