"""Loading a robot's MuJoCo model by name, treating compiler warnings as errors.

``load_mujoco("nao_like")`` compiles ``models/nao_like/scene.xml`` (robot, floor, contact sensors, keyframes);
``scene=False`` compiles the robot MJCF alone. A compile failure or any compiler warning raises
:class:`~walker.errors.ModelError` naming the file and MuJoCo's message, so a model that MuJoCo only half
understands never reaches an experiment.

Servo torque-speed models (``servo=``):

* ``"pd"`` (the files as written): tau = clip(kp (q_ref - q) - kv qdot, +-tau_stall) - d qdot. The torque limit
  does not depend on speed, so large, fast motions can exceed the motors' no-load speed (optimistic).
* ``"dc_motor"``: tau = clip(kp (q_ref - q), +-tau_stall) - (kv + d) qdot. With kv = tau_stall / omega_no_load this
  is a voltage-saturated DC motor: the available torque falls linearly with speed and the joint cannot outrun
  its no-load speed. Below saturation both models give the same torque.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import mujoco

from walker.errors import ModelError, check_choice
from walker.model.files import RobotFiles, find_model


def compile_mjcf(path: Path) -> mujoco.MjModel:
    """Compile the MJCF file ``path``; raise :class:`ModelError` on failure or on any compiler warning."""
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: model file not found")
    return compile_strictly(path, lambda: mujoco.MjModel.from_xml_path(str(path)))


def compile_strictly(path: Path | str, compile: Callable[[], mujoco.MjModel]) -> mujoco.MjModel:
    """``compile()`` with MuJoCo's compiler warnings caught: a failure or any warning is a :class:`ModelError`
    naming ``path``."""
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        model = compile()
    except ValueError as exc:
        raise ModelError(f"{path}: MuJoCo could not compile the model: {exc}") from None
    finally:
        mujoco.set_mju_user_warning(previous)
    if messages:
        raise ModelError(f"{path}: MuJoCo compiler warning(s): " + "; ".join(m.strip() for m in messages))
    return model


SERVO_MODELS = ("pd", "dc_motor")


def load_mujoco(model: str | Path | RobotFiles = "nao_like", scene: bool = True, servo: str = "pd") -> mujoco.MjModel:
    """Compile a model by name (or folder, or :class:`RobotFiles`): the scene by default, else the robot alone.

    Args:
        servo: torque-speed model of the position servos, ``"pd"`` or ``"dc_motor"`` (see the module docstring).
    """
    check_choice("servo", servo, SERVO_MODELS)
    files = model if isinstance(model, RobotFiles) else find_model(model)
    compiled = compile_mjcf(files.scene if scene else files.mjcf)
    if servo == "dc_motor":
        use_dc_motor_servos(compiled)
    return compiled


def use_dc_motor_servos(model: mujoco.MjModel) -> None:
    """Move each position actuator's velocity gain kv out of the force clip, into its joint's damping (in place).

    The back-EMF of a DC motor acts on top of the voltage limit, so at full voltage the torque is
    tau_stall - kv qdot and reaches zero at the no-load speed tau_stall / kv.
    """
    for i in range(model.nu):
        if int(model.actuator_trntype[i]) != int(mujoco.mjtTrn.mjTRN_JOINT) or model.actuator_gear[i, 0] != 1.0:
            raise ModelError(f"actuator {model.actuator(i).name!r} is not a direct joint servo")
        kv = -float(model.actuator_biasprm[i, 2])
        model.dof_damping[model.jnt_dofadr[model.actuator_trnid[i, 0]]] += kv
        model.actuator_biasprm[i, 2] = 0.0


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


def sensor_value(model: mujoco.MjModel, data: mujoco.MjData, name: str):
    """The slice of ``data.sensordata`` of sensor ``name`` (the error lists the sensors)."""
    sensor_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
    if sensor_id < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, i) for i in range(model.nsensor)]
        raise ModelError(f"the model has no sensor {name!r}; sensors: {', '.join(names)}")
    adr, dim = int(model.sensor_adr[sensor_id]), int(model.sensor_dim[sensor_id])
    return data.sensordata[adr : adr + dim]
