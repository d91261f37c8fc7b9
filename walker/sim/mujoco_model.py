"""Loading a robot's MuJoCo model by name, treating compiler warnings as errors.

``load_mujoco("nao_like")`` compiles ``models/nao_like/scene.xml`` (robot, floor, contact sensors, keyframes);
``scene=False`` compiles the robot MJCF alone. A compile failure or any compiler warning raises
:class:`~walker.errors.ModelError` naming the file and MuJoCo's message, so a model that MuJoCo only half
understands never reaches an experiment.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from walker.errors import ModelError
from walker.model.files import RobotFiles, find_model


def compile_mjcf(path: Path) -> mujoco.MjModel:
    """Compile the MJCF file ``path``; raise :class:`ModelError` on failure or on any compiler warning."""
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: model file not found")
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ModelError(f"{path}: MuJoCo could not compile the model: {exc}") from None
    finally:
        mujoco.set_mju_user_warning(previous)
    if messages:
        raise ModelError(f"{path}: MuJoCo compiler warning(s): " + "; ".join(m.strip() for m in messages))
    return model


def load_mujoco(model: str | Path | RobotFiles = "nao_like", scene: bool = True) -> mujoco.MjModel:
    """Compile a model by name (or folder, or :class:`RobotFiles`): the scene by default, else the robot alone."""
    files = model if isinstance(model, RobotFiles) else find_model(model)
    return compile_mjcf(files.scene if scene else files.mjcf)


def keyframe_data(model: mujoco.MjModel, key: str = "stand") -> mujoco.MjData:
    """A fresh ``MjData`` reset to keyframe ``key`` with ``mj_forward`` applied (the error lists the keyframes)."""
    key_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, key)
    if key_id < 0:
        keys = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_KEY, i) for i in range(model.nkey)]
        raise ModelError(f"the model has no keyframe {key!r}; keyframes: {keys}")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, key_id)
    mujoco.mj_forward(model, data)
    return data
