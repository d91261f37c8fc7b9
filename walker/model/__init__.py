"""Robot models on the controller side (never imports MuJoCo).

* :mod:`walker.model.nao_like_spec`: the numbers of the ``nao_like`` robot with their sources, and its stand posture;
* :mod:`walker.model.generate`: writes ``models/nao_like/`` (MJCF, scene, URDF) from the spec;
* :mod:`walker.model.files`: finds a model folder in an installed package or in the repository;
* :mod:`walker.model.pinocchio_model`: builds the Pinocchio model (free flyer) from the URDF or the MJCF;
* :mod:`walker.model.joint_map`: joint names and orders between MuJoCo qpos/qvel and Pinocchio q/v.

The MuJoCo side lives in :mod:`walker.sim.mujoco_model`.
"""

from walker.model.files import RobotFiles, available_models, find_model
from walker.model.joint_map import JointMap
from walker.model.nao_like_spec import FSR_SITES, JOINT_NAMES, UNACTUATED_JOINTS, stand_posture
from walker.model.pinocchio_model import frame_id, load_pinocchio

__all__ = [
    "FSR_SITES",
    "JOINT_NAMES",
    "UNACTUATED_JOINTS",
    "JointMap",
    "RobotFiles",
    "available_models",
    "find_model",
    "frame_id",
    "load_pinocchio",
    "stand_posture",
]
