"""The URDF loads in yourdfpy and carries the MJCF's joints, limits, efforts and frames."""

from __future__ import annotations

import numpy as np
import pytest
import yourdfpy

from walker.model import JOINT_NAMES
from walker.model.nao_like_spec import SITES


@pytest.fixture(scope="module")
def urdf(files):
    return yourdfpy.URDF.load(str(files.urdf), build_scene_graph=False, load_meshes=False)


def test_joint_names_and_limits_equal_the_mjcf(urdf, mj_model):
    revolute = {name: j for name, j in urdf.joint_map.items() if j.type == "revolute"}
    mj_hinges = [mj_model.joint(i).name for i in range(mj_model.njnt) if mj_model.jnt_type[i] == 3]
    assert sorted(revolute) == sorted(mj_hinges) == sorted(JOINT_NAMES)
    for name, joint in revolute.items():
        lower, upper = mj_model.joint(name).range
        assert joint.limit.lower == pytest.approx(lower, abs=1e-12)
        assert joint.limit.upper == pytest.approx(upper, abs=1e-12)
        np.testing.assert_allclose(joint.axis, mj_model.joint(name).axis, atol=1e-11)
        if name == "RHipYawPitch":  # no actuator of its own: the effort is the (shared) motor's
            assert joint.mimic is not None and joint.mimic.joint == "LHipYawPitch" and joint.mimic.multiplier == 1
            name = "LHipYawPitch"
        assert joint.limit.effort == pytest.approx(mj_model.actuator(name).forcerange[1], abs=1e-12)


def test_fixed_frames_match_the_mjcf_sites(urdf, mj_model):
    for site in SITES:
        joint = urdf.joint_map[f"{site.name}_fixed"]
        assert joint.type == "fixed" and joint.parent == site.link and joint.child == site.name
        np.testing.assert_allclose(joint.origin[:3, 3], mj_model.site(site.name).pos, atol=1e-12)


def test_actuated_joints_exclude_the_mimic_joint(urdf):
    assert "RHipYawPitch" not in urdf.actuated_joint_names
    assert len(urdf.actuated_joint_names) == len(JOINT_NAMES) - 1
