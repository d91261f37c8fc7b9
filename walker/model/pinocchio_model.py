"""Building the Pinocchio model of a robot (free-flyer base) from its URDF, or from its MJCF.

The URDF is the default: it carries the sole, IMU and FSR frames as fixed links, which Pinocchio turns into
frames of the same names. ``source="mjcf"`` goes through ``pin.buildModelFromMJCF`` on the robot MJCF (MJCF sites
become frames with the same names); it gives the same kinematics and inertias and is kept as a cross-check.

The HipYawPitch coupling is *not* built in: Pinocchio sees RHipYawPitch as an independent joint (the URDF's
``<mimic>`` is ignored), so q has the same layout as MuJoCo's qpos and the coupling stays a constraint for the
controller to respect (as MuJoCo's joint equality does).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from walker.errors import ModelError
from walker.model.files import RobotFiles, find_model

if TYPE_CHECKING:
    import pinocchio as pin

ROOT_JOINT = "root"
SOURCES = ("urdf", "mjcf")


def load_pinocchio(model: str | Path | RobotFiles = "nao_like", source: str = "urdf") -> pin.Model:
    """Return the ``pin.Model`` of ``model`` with a free-flyer root joint named ``root``.

    Args:
        model: a model name, a model folder, or :class:`RobotFiles` from :func:`find_model`.
        source: ``"urdf"`` (default) or ``"mjcf"``.

    Raises:
        ModelError: unknown model, missing or malformed file (naming the path), or an unknown ``source``.
    """
    import pinocchio as pin

    if source not in SOURCES:
        raise ModelError(
            f"source = {source!r} is not a valid choice; valid choices: " + ", ".join(repr(s) for s in SOURCES)
        )
    files = model if isinstance(model, RobotFiles) else find_model(model)
    path = files.urdf if source == "urdf" else files.mjcf
    try:
        if source == "urdf":
            built = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer(), ROOT_JOINT)
        else:
            # The MJCF's <freejoint name="root"> becomes Pinocchio's free-flyer joint "root".
            built = pin.buildModelFromMJCF(str(path))
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{path}: Pinocchio could not build the model: {exc}") from None
    if built.nq < 7 or built.names[1] != ROOT_JOINT or built.joints[1].shortname() != "JointModelFreeFlyer":
        raise ModelError(
            f"{path}: expected a free-flyer root joint {ROOT_JOINT!r}, got {built.names[1]!r} "
            f"({built.joints[1].shortname()})"
        )
    return built


def frame_id(model: pin.Model, name: str) -> int:
    """Id of the frame ``name``; the error lists the frames that do exist (sites, soles, links)."""
    if not model.existFrame(name):
        names = sorted({f.name for f in model.frames})
        raise ModelError(f"the Pinocchio model has no frame {name!r}; frames: {', '.join(names)}")
    return int(model.getFrameId(name))
