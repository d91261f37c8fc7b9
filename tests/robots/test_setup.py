"""The Pinocchio side of a description: names checked against the model, the stand, the RobotSetup, the derived
settings."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from tests.robots.conftest import SHIPPED
from walker.control.config import WalkerConfig
from walker.gait import WalkLimits
from walker.robots import DescriptionError, load_robot
from walker.robots.derive import REFERENCE, RobotGeometry, derive_limits, derive_settings, gains_summary


def test_nao_like_description_states_its_generators_spec(robots):
    """nao_like's description says what walker.model's generator made (the URDF, the stand posture, the FSR load
    points, the motors' servo gains), to the last bit."""
    from walker.model import load_pinocchio, stand_posture
    from walker.model.generate import motor_of, servo_parameters
    from walker.model.nao_like_spec import JOINTS, fsr_load_points

    setup = robots["nao_like"].setup
    kin = setup.kinematics
    reference = load_pinocchio("nao_like")
    assert kin.joint_names == tuple(reference.names[2:])
    q = pin.neutral(reference)
    for name, angle in stand_posture().items():
        q[7 + kin.joint_names.index(name)] = angle
    data = reference.createData()
    pin.framesForwardKinematics(reference, data, q)
    q[2] -= data.oMf[reference.getFrameId("l_sole")].translation[2]
    assert np.array_equal(setup.q_stand, q)  # bit for bit
    assert setup.frames.left_fsr == ("LFsrFL", "LFsrFR", "LFsrRL", "LFsrRR")
    assert setup.frames.left_fsr_points == fsr_load_points("L")
    assert setup.frames.right_fsr_points == fsr_load_points("R")
    assert (setup.torso_frame, setup.coupled_joints) == ("torso", (("LHipYawPitch", "RHipYawPitch"),))
    legs = ("HipYawPitch", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")
    assert setup.held_joints == tuple(n for n in kin.joint_names if not any(n.endswith(j) for j in legs))
    for key, gains in (("kp", setup.servo_stiffness), ("kv", setup.servo_damping)):
        want = [servo_parameters(motor_of(n))[key] if JOINTS[n].actuated else 0.0 for n in kin.joint_names]
        assert np.array_equal(gains, want), key


@pytest.mark.parametrize("name", SHIPPED)
def test_stand_has_flat_soles_on_the_floor_and_the_com_over_the_feet(robots, name):
    r = robots[name]
    setup, d = r.setup, r.description
    soles = setup.sole_positions()
    kin = setup.kinematics
    kin.update(setup.q_stand, jacobians=False)
    for side, frame in (("left", setup.frames.left_sole), ("right", setup.frames.right_sole)):
        M = kin.placement(frame)
        assert math.acos(min(1.0, M.rotation[2, 2])) < 0.01
        assert soles[side][2] == pytest.approx(0.0, abs=0.005)
    assert min(s[2] for s in soles.values()) == pytest.approx(0.0, abs=1e-12)
    com = setup.com()
    x_min, x_max, _, _ = d.feet.rectangle("left")
    assert soles["left"][0] + x_min < com[0] < soles["left"][0] + x_max  # over the feet fore and aft
    assert soles["right"][1] < com[1] < soles["left"][1]  # between them sideways
    for name_ in setup.held_joints:
        assert name_ not in d.legs.joints()


@pytest.mark.parametrize("name", SHIPPED)
def test_servo_gains_and_followers(robots, name):
    r = robots[name]
    setup, d = r.setup, r.description
    followers = set(d.legs.followers())
    for i, joint in enumerate(setup.kinematics.joint_names):
        if joint in followers:
            assert setup.servo_stiffness[i] == 0.0
        else:
            assert setup.servo_stiffness[i] > 0.0 and setup.servo_damping[i] >= 0.0


def test_talos_gains_follow_the_effort_limits(robots):
    setup = robots["talos"].setup
    names = setup.kinematics.joint_names
    kp = dict(zip(names, setup.servo_stiffness, strict=True))
    kv = dict(zip(names, setup.servo_damping, strict=True))
    assert kp["leg_left_4_joint"] == pytest.approx(300.0 / 0.05)  # URDF effort 300 N m, saturation 0.05 rad
    assert kv["leg_left_4_joint"] == pytest.approx(0.04 * 6000.0)
    assert kp["gripper_left_joint"] == pytest.approx(1.0 / 0.05)


def _problems(path) -> tuple[str, ...]:
    with pytest.raises(DescriptionError) as info:
        load_robot(path)
    return info.value.problems


def test_wrong_names_are_named(write_description):
    path = write_description(
        "talos",
        (r'knee = "leg_left_4_joint"', 'knee = "leg_left_44_joint"'),
        (r'ankle_pitch = "leg_left_5_joint"', 'ankle_pitch = "SWAP"'),  # the two ankle pitch joints swapped
        (r'ankle_pitch = "leg_right_5_joint"', 'ankle_pitch = "leg_left_5_joint"'),
        (r'ankle_pitch = "SWAP"', 'ankle_pitch = "leg_right_5_joint"'),
        (r'sole = "right_sole_link"', 'sole = "right_sole"'),
        (r'frame = "imu_link"', 'frame = { name = "imu", body = "torso_9_link" }'),
        (r'joints = \["gripper_\*"\]', 'joints = ["gripper_*", "finger_*"]'),
    )
    problems = _problems(path)
    assert any(
        p.startswith("legs.left.knee: no joint 'leg_left_44_joint' in the model; joints: arm_left_1") for p in problems
    )
    assert any(
        p.startswith("legs.left.ankle_pitch: joint 'leg_right_5_joint' does not move feet.left.body 'leg_left_6_link'")
        for p in problems
    )
    assert any(p.startswith("feet.right.sole: no frame 'right_sole' in the model") for p in problems)
    assert any(p.startswith("sensors.imu.frame.body: no body 'torso_9_link' in the model") for p in problems)
    assert any(p.startswith("legs.right.ankle_pitch: joint 'leg_left_5_joint' does not move") for p in problems)
    assert len(problems) == 5  # the servo group still matches the grippers


def test_servo_groups_must_cover_every_joint_once(write_description):
    path = write_description(
        "talos",
        (
            r'joints = \["leg_\*", "torso_\*", "arm_\*", "head_\*"\]',
            'joints = ["leg_*", "torso_*", "head_*", "gripper_left*"]',
        ),
        (r'joints = \["gripper_\*"\]', 'joints = ["gripper_*", "wheel_*"]'),
    )
    problems = _problems(path)
    assert "actuators.servo: joint 'arm_left_1_joint' has no servo (no group's joints match it)" in problems
    assert "actuators.servo: joint 'gripper_left_joint' is matched by groups [0, 1] (one group per joint)" in problems


def test_stand_problems(write_description):
    path = write_description(
        "talos",
        (r"leg_left_4_joint = 0.859395", "leg_left_4_joint = 3.0"),
        (r"leg_right_5_joint = -0.448041", "leg_right_5_joint = -0.448041, leg_right_6_joint = 0.2"),
        (r"torso_2_joint = 0.006761", "torso_2_joint = 0.006761, wrist_joint = 0.1"),
    )
    problems = _problems(path)
    assert any(
        p.startswith("stand.joints.leg_left_4_joint: 3.0 rad is outside the joint's limits [0, 2.61") for p in problems
    )
    assert any("the right sole frame 'right_sole_link' is tilted by 0.2000 rad at the stand" in p for p in problems)
    assert any(p.startswith("stand.joints.wrist_joint: no 1-DoF joint 'wrist_joint' in the model") for p in problems)


def test_added_frames_sit_where_the_description_puts_them(robots):
    r = robots["g1"]
    model = r.pinocchio.model
    data = model.createData()
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    foot = data.oMf[model.getFrameId("left_ankle_roll_link", pin.FrameType.BODY)]
    sole = data.oMf[model.getFrameId("left_sole")]
    np.testing.assert_allclose(foot.actInv(sole).translation, [0.0, 0.0, -0.035], atol=1e-15)
    np.testing.assert_allclose(foot.actInv(sole).rotation, np.eye(3), atol=1e-15)


# ------------------------------------------------------------------------------------------------ derived


def test_the_reference_robot_derives_the_walkers_tuned_settings(robots):
    """The formulas give nao_like the walker's tuned settings exactly; its LIPM height and foot point mass are
    tuned values its description gives."""
    s = derive_settings(REFERENCE)
    w = WalkerConfig()
    for name in (
        "control_dt",
        "step_height",
        "zmp_heel",
        "zmp_toe",
        "zmp_inward",
        "zmp_path_stride",
        "foot_mass_height",
    ):
        assert getattr(s, name) == getattr(w, name), name
    assert int(s.horizon) == w.horizon and s.foot_mass == 0.0 and s.ik_extrapolate == 1.0
    limits = derive_limits(REFERENCE)
    for name, value in limits.items():
        assert value == getattr(WalkLimits(), name), name
    assert s.min_torso_height == 0.20 and s.max_tilt == pytest.approx(math.radians(45))
    nao = robots["nao_like"].extras.settings
    assert (nao.com_height, nao.foot_mass) == (w.com_height, w.foot_mass)
    assert nao.walker_config_fields() == {k: getattr(w, k) for k in nao.walker_config_fields()}


def test_the_balance_settings_scale_from_the_strategies_defaults():
    from walker.balance.registry import BalanceConfig
    from walker.experiments.metrics import StabilityCriteria
    from walker.robots.derive import derive_balance, impulse_scale, stability_levels

    defaults = BalanceConfig()
    for key, value in derive_balance(REFERENCE).items():
        table, field = key.split(".")
        assert getattr(getattr(defaults, table), field) == value, key
    levels = {k: getattr(StabilityCriteria(), k) for k in ("zmp_error", "com_velocity_error")}
    assert stability_levels(REFERENCE, levels) == levels
    assert impulse_scale(REFERENCE) == 1.0
    big = dataclasses.replace(REFERENCE, mass=4 * REFERENCE.mass, leg_length=4 * REFERENCE.leg_length)
    assert (
        derive_balance(big)["limits.max_dx"] == pytest.approx(4 * defaults.limits.max_dx) and impulse_scale(big) == 8.0
    )
    assert stability_levels(big, levels)["com_velocity_error"] == pytest.approx(2 * levels["com_velocity_error"])


def test_the_ik_warm_start_follows_the_free_directions(robots):
    """Six independent joints per leg leave the pelvis free to turn between the soles (Talos, G1): the IK then
    starts each tick from its last solution, not from the extrapolation that carries the free motion on. The
    Nao's coupled hip yaws leave no free direction."""
    free = {name: robots[name].extras.geometry.ik_free_directions for name in SHIPPED}
    assert free == {"nao_like": 0, "talos": 1, "g1": 1, "romeo": 1}
    assert [robots[name].setup.ik_config(2).extrapolate for name in SHIPPED] == [True, False, False, False]


def test_scaling_by_similarity():
    big = RobotGeometry(
        mass=40.0,
        com_height=0.52,
        leg_length=4 * REFERENCE.leg_length,
        root_height=2 * REFERENCE.root_height,
        stance_width=3 * REFERENCE.stance_width,
        sole_length=2 * REFERENCE.sole_length,
        sole_width=1.5 * REFERENCE.sole_width,
        leg_mass=5.0,
    )
    s, ref = derive_settings(big), derive_settings(REFERENCE)
    assert s.step_height == pytest.approx(4 * ref.step_height)
    assert s.zmp_toe == pytest.approx(2 * ref.zmp_toe) and s.zmp_inward == pytest.approx(1.5 * ref.zmp_inward)
    assert s.weight_torso == pytest.approx(16 * ref.weight_torso)
    assert s.min_torso_height == pytest.approx(2 * ref.min_torso_height) and s.foot_mass == 0.0
    lim, ref_lim = derive_limits(big), derive_limits(REFERENCE)
    assert lim["max_speed_forward"] == pytest.approx(2 * ref_lim["max_speed_forward"])  # sqrt(4)
    assert lim["max_turn_rate"] == pytest.approx(0.5 * ref_lim["max_turn_rate"])
    assert lim["min_step_width"] == pytest.approx(3 * ref_lim["min_step_width"])
    assert lim["max_step_duration"] == ref_lim["max_step_duration"]
    over = derive_settings(big, {"horizon": 120.0, "step_height": 0.05})
    assert over.horizon == 120.0 and over.step_height == 0.05


@pytest.mark.parametrize("name", SHIPPED)
def test_the_horizon_holds_the_preview_gains(robots, name):
    settings = robots[name].extras.settings
    share = gains_summary(settings)["preview_share"]
    assert share > 0.995  # more than 99.5 % of the preview gains' sum inside the horizon
    shorter = derive_settings(robots[name].extras.geometry, {"horizon": settings.horizon - 30})
    assert gains_summary(shorter)["preview_share"] < share


@pytest.mark.parametrize("name", SHIPPED)
def test_derived_settings_make_a_walker_config_and_limits(robots, name):
    ext = robots[name].extras
    config = ext.walker_config()
    assert config.com_height == ext.settings.com_height and config.horizon == int(ext.settings.horizon)
    assert config.foot_mass == ext.settings.foot_mass  # not clipped: Talos' legs weigh 17.6 kg
    if "com_height" not in robots[name].description.walker:  # nao_like gives its tuned 0.26 m
        assert config.com_height == pytest.approx(ext.geometry.com_height, rel=1e-11)
    command = ext.walk_command(step_width=ext.geometry.stance_width)
    assert command.speed_x == ext.gait.speed and command.limits == ext.walk_limits()


def test_locked_joints_leave_both_models_and_agree(write_description):
    from walker.sim.robot_model import agreement, build_mujoco

    path = write_description(
        "g1",
        (r'^root = "pelvis"$', 'root = "pelvis"\nlocked = ["*_wrist_*"]'),
        (r'^meshes = "floor"$', 'meshes = "off"'),
    )
    robot = load_robot(path)
    names = robot.setup.kinematics.joint_names
    assert len(names) == 29 - 6 and not any("wrist" in n for n in names)
    mj = build_mujoco(robot.description)
    assert mj.model.nu == 23 and any(line.startswith("6 locked joint(s) removed") for line in mj.added)
    worst, _ = agreement(mj.model, robot.pinocchio.model, configurations=2)
    assert max(worst.values()) < 1e-9
    assert robot.pinocchio.geometry.mass == pytest.approx(33.34114202, rel=1e-12)  # the wrists' mass merged


def test_locking_problems(write_description):
    path = write_description(
        "g1",
        (r'^root = "pelvis"$', 'root = "pelvis"\nlocked = ["left_knee_joint", "finger_*"]'),
    )
    problems = _problems(path)
    assert "model.locked: locks leg joint 'left_knee_joint'" in problems


def test_a_joint_moving_no_mass_is_named(robots):
    from walker.robots.description import Problems
    from walker.robots.kinematics import check_masses

    model = robots["g1"].pinocchio.model.copy()
    j = model.getJointId("left_wrist_yaw_joint")
    model.inertias[j] = pin.Inertia.Zero()
    problems = Problems()
    check_masses(model, problems)
    assert problems.items == [
        "model.locked: joint 'left_wrist_yaw_joint' moves no mass or no inertia (MuJoCo cannot simulate it): lock it "
        "(model.locked) or give its link an <inertial>"
    ]


def test_gait_and_limits_must_fit(write_description):
    path = write_description("talos", (r"^speed = 0.1$", "speed = 0.5"))
    (problem,) = _problems(path)
    assert problem.startswith("gait: WalkCommand.speed_x") and "(the limits, derived or given in [limits])" in problem
    path = write_description("talos", (r"^\[gait\]", "[limits]\nmin_step_width = 0.3\n\n[gait]"))
    (problem,) = _problems(path)
    assert problem.startswith("limits: WalkLimits.max_step_width")
    path = write_description("talos", (r"^\[gait\]", "[walker]\nhorizon = 150.5\n\n[gait]"))
    assert _problems(path) == ("walker: walker.horizon = 150.5 must be a whole number of frames >= 4",)
