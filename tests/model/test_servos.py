"""Servo behaviour: step responses of a leg joint with the base held, in both torque-speed models."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from walker.errors import ConfigError
from walker.model.nao_like_spec import GEAR_DAMPING_FRACTION, MOTORS
from walker.sim.mujoco_model import keyframe_data, load_mujoco, use_dc_motor_servos


def _fixed_base(files) -> mujoco.MjModel:
    """The robot with its torso welded to the world and gravity off, so a joint sees only its servo."""
    spec = mujoco.MjSpec.from_file(str(files.mjcf))
    spec.delete(spec.joint("root"))
    spec.body("torso").pos = [0.0, 0.0, 1.0]
    model = spec.compile()
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_GRAVITY
    return model


def _knee_step(model: mujoco.MjModel, step: float = 1.0) -> tuple[float, float, float]:
    """Peak speed [rad/s], 90 % rise time [s] and final error [rad] of a LKneePitch step from the zero pose."""
    data = mujoco.MjData(model)
    for side, angle in (("L", -0.05), ("R", 0.05)):  # ElbowRoll's zero is outside its range
        data.qpos[model.joint(f"{side}ElbowRoll").qposadr[0]] = angle
        data.ctrl[model.actuator(f"{side}ElbowRoll").id] = angle
    data.ctrl[model.actuator("LKneePitch").id] = step
    qs, vs = [], []
    for _ in range(500):
        mujoco.mj_step(model, data)
        qs.append(data.joint("LKneePitch").qpos[0])
        vs.append(data.joint("LKneePitch").qvel[0])
    rise = (int(np.argmax(np.array(qs) >= 0.9 * step)) + 1) * model.opt.timestep
    return float(np.max(np.abs(vs))), rise, step - qs[-1]


def test_dc_motor_servo_cannot_outrun_the_no_load_speed(files):
    pd_model = _fixed_base(files)
    dc_model = _fixed_base(files)
    use_dc_motor_servos(dc_model)
    no_load = MOTORS["leg_pitch"].no_load_speed
    pd_peak, pd_rise, pd_err = _knee_step(pd_model)
    dc_peak, dc_rise, dc_err = _knee_step(dc_model)
    # At full torque, back-EMF plus gear damping balance the stall torque at no_load / (1 + GEAR_DAMPING_FRACTION)
    # for an isolated joint; reactions from the neighbouring (servoed, hence slightly compliant) joints add a little.
    terminal = no_load / (1.0 + GEAR_DAMPING_FRACTION)
    assert 0.95 * terminal < dc_peak < no_load
    assert pd_peak > 2 * no_load  # the PD servo's torque limit does not depend on speed
    assert dc_rise > 2 * pd_rise
    assert abs(pd_err) < 1e-3 and abs(dc_err) < 1e-3


def test_both_servo_models_give_the_same_torque_below_saturation(files):
    pd_model, dc_model = _fixed_base(files), _fixed_base(files)
    use_dc_motor_servos(dc_model)
    rng = np.random.default_rng(2)
    qvel = rng.normal(scale=0.5, size=pd_model.nv)
    totals = []
    for model in (pd_model, dc_model):
        data = mujoco.MjData(model)
        data.qvel[:] = qvel
        data.ctrl[:] = 0.01
        for i in range(model.nu):
            data.qpos[model.jnt_qposadr[model.actuator_trnid[i, 0]]] = 0.0
        mujoco.mj_forward(model, data)
        totals.append(data.qfrc_actuator - model.dof_damping * data.qvel)
    np.testing.assert_allclose(totals[0], totals[1], atol=1e-12)


def test_stand_holds_with_dc_motor_servos():
    model = load_mujoco("nao_like", servo="dc_motor")
    data = keyframe_data(model, "stand")
    com0 = data.subtree_com[model.body("torso").id].copy()
    for _ in range(1000):
        mujoco.mj_step(model, data)
    assert np.linalg.norm(data.subtree_com[model.body("torso").id] - com0) < 0.005
    with pytest.raises(ConfigError, match="servo = 'fast' is not a valid choice; valid choices: 'pd', 'dc_motor'"):
        load_mujoco("nao_like", servo="fast")
