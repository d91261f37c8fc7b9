"""The model folder itself: files present, generated files up to date, every joint driven or explained."""

from __future__ import annotations

import re

import numpy as np
import pytest

from walker.model import UNACTUATED_JOINTS, available_models, find_model
from walker.model import generate as gen
from walker.model.nao_like_spec import MOTORS, SERVO_SATURATION_ERROR


def test_model_folder_has_all_files(files):
    for path in (files.mjcf, files.scene, files.urdf, files.root / "README.md", files.root / "CHANGELOG.md"):
        assert path.is_file() and path.stat().st_size > 0, path
    assert "nao_like" in available_models()
    assert re.search(r"^## \[\d+\.\d+\.\d+\] - \d{4}-\d{2}-\d{2}$", (files.root / "CHANGELOG.md").read_text(), re.M)


def test_committed_files_equal_the_generator_output(files, tmp_path):
    written = gen.write(tmp_path)
    assert {p.name for p in written} == {files.mjcf.name, files.scene.name, files.urdf.name}
    for path in written:
        committed = (files.root / path.name).read_text(encoding="utf-8")
        assert committed == path.read_text(encoding="utf-8"), (
            f"{files.root / path.name} is stale: run `python -m walker.model.generate`"
        )


def test_model_card_joint_table_is_the_generated_one(files):
    card = (files.root / "README.md").read_text(encoding="utf-8")
    hint = "paste the output of `python -m walker.model.generate --table` into the card"
    assert gen.joint_table_markdown() in card, hint
    assert gen.body_table_markdown() in card, hint
    assert gen.motor_table_markdown() in card, hint


def test_every_joint_has_an_actuator_or_a_documented_reason(mj_model, files):
    card = (files.root / "README.md").read_text(encoding="utf-8")
    actuated = {mj_model.joint(int(mj_model.actuator_trnid[i, 0])).name for i in range(mj_model.nu)}
    for j in range(mj_model.njnt):
        name = mj_model.joint(j).name
        if mj_model.jnt_type[j] == 0:  # the free joint "root" is the floating base
            continue
        if name in actuated:
            assert mj_model.actuator(name).trnid[0] == j  # the actuator is named like its joint
            continue
        assert name in UNACTUATED_JOINTS, f"joint {name} has no actuator and no documented reason"
        assert f"`{name}` has no actuator" in card
        # ... and is held by an equality to an actuated joint.
        eq = [e for e in range(mj_model.neq) if j in (mj_model.eq_obj1id[e], mj_model.eq_obj2id[e])]
        assert len(eq) == 1
        other = ({int(mj_model.eq_obj1id[eq[0]]), int(mj_model.eq_obj2id[eq[0]])} - {j}).pop()
        assert mj_model.joint(other).name in actuated
        np.testing.assert_array_equal(mj_model.eq_data[eq[0], :5], [0, 1, 0, 0, 0])


def test_servo_parameters_follow_the_motor_data(mj_model):
    """kp = stall torque / saturation error, kv = stall torque / no-load speed, forcerange = stall torque."""
    for i in range(mj_model.nu):
        act = mj_model.actuator(i)
        motor = MOTORS[gen.motor_of(act.name)]
        assert act.gainprm[0] == np.float64(float(gen._f(motor.stall_torque / SERVO_SATURATION_ERROR)))
        assert act.forcerange[1] == float(gen._f(motor.stall_torque)) == -act.forcerange[0]
        assert -act.biasprm[2] == float(gen._f(motor.back_emf_damping))
        joint = mj_model.joint(int(act.trnid[0]))
        assert joint.armature[0] == float(gen._f(motor.armature))
    # Spot values from the reference (DS6 / HULKs NAO.proto): knee 8.50525 N m, hip roll 13.0845 N m.
    assert mj_model.actuator("LKneePitch").forcerange[1] == 8.50525
    assert mj_model.actuator("LHipRoll").forcerange[1] == 13.0845


def test_find_model_prefers_the_installed_package_copy(tmp_path, monkeypatch, files):
    import shutil

    import walker.model.files as model_files

    package = tmp_path / "site-packages" / "walker"
    shutil.copytree(files.root, package / "_models" / "nao_like")
    monkeypatch.setattr(model_files, "_PACKAGE_DIR", package)
    found = find_model("nao_like")
    assert found.root == package / "_models" / "nao_like"
    assert found.urdf == found.root / "nao_like.urdf"


@pytest.mark.parametrize("name", available_models())
def test_every_model_folder_compiles_carries_the_sensor_convention_and_stands(name):
    """Conformance over all model folders: what walker.sim expects of any robot model."""
    import mujoco

    from walker.sim.mujoco_model import keyframe_data, load_mujoco, sensor_value

    model = load_mujoco(name)  # raises on any compiler warning
    hinges = [model.joint(j).name for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    data = keyframe_data(model, "stand")
    for sensor in (
        ["imu_quat", "imu_gyro", "imu_acc", "l_foot_contact", "r_foot_contact"]
        + [f"{j}_{kind}" for j in hinges for kind in ("pos", "vel")]
        + [f"{side}Fsr{k}" for side in "LR" for k in ("FL", "FR", "RL", "RR")]
    ):
        sensor_value(model, data, sensor)  # raises ModelError naming the missing sensor
    for site in ("imu", "l_sole", "r_sole"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site) >= 0, site
    torso = model.body("torso").id
    height0 = data.xpos[torso][2]
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert abs(data.xpos[torso][2] - height0) < 0.01
    assert sum(int(w.number) for w in data.warning) == 0
