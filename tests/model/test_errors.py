"""Bad input: missing or malformed model files and unknown names give errors naming the path and the problem."""

from __future__ import annotations

import shutil

import pytest

from walker.errors import ModelError
from walker.model import JointMap, find_model, frame_id, load_pinocchio
from walker.sim.mujoco_model import compile_mjcf, keyframe_data, load_mujoco


@pytest.fixture
def model_copy(files, tmp_path):
    folder = tmp_path / "nao_like"
    shutil.copytree(files.root, folder)
    return folder


def test_unknown_model_name_lists_the_available_models():
    with pytest.raises(ModelError, match=r"unknown model 'nao_lik'; available models: .*nao_like"):
        find_model("nao_lik")


def test_missing_folder_and_missing_files_name_the_path(model_copy, tmp_path):
    with pytest.raises(ModelError, match=rf"{tmp_path / 'nowhere'}: model folder not found"):
        find_model(tmp_path / "nowhere")
    (model_copy / "nao_like.urdf").unlink()
    with pytest.raises(ModelError, match=rf"{model_copy / 'nao_like.urdf'}: model file not found"):
        find_model(model_copy)
    with pytest.raises(ModelError, match="nao_like.urdf: model file not found"):
        load_pinocchio(model_copy)


def test_malformed_xml_names_the_file_and_the_position(model_copy):
    scene = model_copy / "scene.xml"
    scene.write_text(scene.read_text()[:200])
    with pytest.raises(ModelError, match=rf"{scene}: malformed XML: .*line \d+, column \d+"):
        load_mujoco(model_copy)


def test_wrong_root_element_is_reported(model_copy):
    urdf = model_copy / "nao_like.urdf"
    urdf.write_text("<mujoco/>")
    with pytest.raises(ModelError, match=rf"{urdf}: root element is <mujoco>, expected <robot>"):
        find_model(model_copy)


def test_mujoco_compile_errors_and_warnings_name_the_file(model_copy, tmp_path):
    robot = model_copy / "nao_like.xml"
    robot.write_text(robot.read_text().replace('<freejoint name="root" />', '<freejoint name="root" bogus="1" />'))
    with pytest.raises(
        ModelError,
        match=rf"{robot}|{model_copy / 'scene.xml'}: MuJoCo could not compile the model: "
        r".*bogus",
    ):
        load_mujoco(model_copy)
    warn = tmp_path / "warn.xml"
    warn.write_text(
        '<mujoco><compiler settotalmass="5"/><worldbody><body><freejoint/><geom size="0.1"/></body>'
        "</worldbody></mujoco>"
    )
    with pytest.raises(ModelError, match=rf"{warn}: MuJoCo compiler warning\(s\): .*settotalmass"):
        compile_mjcf(warn)
    with pytest.raises(ModelError, match=rf"{tmp_path / 'none.xml'}: model file not found"):
        compile_mjcf(tmp_path / "none.xml")


def test_pinocchio_rejects_a_broken_urdf_naming_it(model_copy):
    urdf = model_copy / "nao_like.urdf"
    urdf.write_text(urdf.read_text().replace('<child link="neck" />', '<child link="no_such_link" />'))
    with pytest.raises(ModelError, match=rf"{urdf}: Pinocchio could not build the model"):
        load_pinocchio(model_copy)
    with pytest.raises(ModelError, match="source = 'sdf' is not a valid choice; valid choices: 'urdf', 'mjcf'"):
        load_pinocchio("nao_like", source="sdf")


def test_unknown_keyframe_frame_and_joint_names_list_the_valid_ones(mj_model, pin_urdf, joint_map):
    with pytest.raises(ModelError, match=r"no keyframe 'crouch'; keyframes: \['stand'\]"):
        keyframe_data(mj_model, "crouch")
    with pytest.raises(ModelError, match=r"no frame 'l_toe'; frames: .*l_sole"):
        frame_id(pin_urdf, "l_toe")
    with pytest.raises(ModelError, match=r"unknown \['LKnee'\], missing \['LKneePitch'\]"):
        angles = dict.fromkeys(joint_map.joint_names, 0.0)
        angles["LKnee"] = angles.pop("LKneePitch")
        joint_map.joint_vector(angles)


def test_joint_map_rejects_models_with_different_joints(mj_model, pin_urdf):
    import mujoco

    other = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><freejoint name="root"/><geom size="0.1"/>'
        '<body><joint name="HeadYaw"/><geom size="0.1"/></body></body></worldbody></mujoco>'
    )
    with pytest.raises(ModelError, match=r"joints differ: only in MuJoCo \[\], only in Pinocchio \['HeadPitch'"):
        JointMap.from_models(other, pin_urdf)
