"""The spec's numbers: physically valid inertias, the stand posture's closed-form leg angles, sourced values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from walker.errors import ConfigError
from walker.model import generate as gen
from walker.model import nao_like_spec as spec


def test_every_inertia_is_positive_definite_and_satisfies_the_triangle_inequality():
    for link in spec.LINKS:
        ixx, iyy, izz, ixy, ixz, iyz = link.inertial.inertia
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        principal = np.linalg.eigvalsh(tensor)
        assert principal.min() > 0, link.name
        a, b, c = principal
        assert a + b >= c and a + c >= b and b + c >= a, link.name


def test_masses_are_the_urdf5_masses():
    masses = {link.name: link.inertial.mass for link in spec.LINKS}
    assert masses["torso"] == 1.04956 and masses["head"] == 0.60533 and masses["l_thigh"] == 0.38968
    leg_links = ("pelvis", "hip", "thigh", "tibia", "ankle_pitch", "foot")
    legs = sum(masses[f"{side}_{name}"] for side in "lr" for name in leg_links)
    assert legs == pytest.approx(2 * 1.20744, abs=1e-9)  # reference M16: one leg 1.20744 kg


@pytest.mark.parametrize("hip_height", [0.20, 0.225, 0.23, 0.24])
def test_leg_pitch_angles_put_the_hip_at_the_height_above_a_level_sole(hip_height):
    hip, knee, ankle = spec.leg_pitch_angles(hip_height)
    q = {"LHipPitch": hip, "LKneePitch": knee, "LAnklePitch": ankle}
    poses = gen.site_poses(q)
    rot, sole = poses["l_sole"]
    hip_point = gen.link_poses(q)["l_thigh"][1]
    np.testing.assert_allclose(rot, np.eye(3), atol=1e-14)
    assert hip_point[2] - sole[2] == pytest.approx(hip_height, abs=1e-14)
    assert sole[0] == pytest.approx(hip_point[0], abs=1e-14)  # ankle straight under the hip


def test_stand_posture_matches_the_reference_walk_stand():
    """Reference section 6: hip height 0.230 m -> hip -24.7 deg, knee 48.7 deg, ankle -24.0 deg."""
    q = spec.stand_posture()
    assert math.degrees(q["LHipPitch"]) == pytest.approx(-24.7, abs=0.1)
    assert math.degrees(q["LKneePitch"]) == pytest.approx(48.7, abs=0.1)
    assert math.degrees(q["LAnklePitch"]) == pytest.approx(-24.0, abs=0.1)
    assert q["LShoulderRoll"] == -q["RShoulderRoll"] > 0  # arms away from the body on both sides
    with pytest.raises(ConfigError, match=r"hip_height = 0.5 m is out of range; valid range is \[0.04809, 0.24809\] m"):
        spec.leg_pitch_angles(0.5)


def test_motor_derivations():
    knee = spec.MOTORS["leg_pitch"]
    assert knee.stall_torque == pytest.approx(8.50525)  # 65 mN m x 130.85
    assert knee.no_load_speed == pytest.approx(6.96, abs=0.01)  # 8700 rpm / 130.85 (reference 3.3)
    assert spec.MOTORS["leg_roll"].no_load_speed == pytest.approx(4.53, abs=0.01)
    assert spec.MOTORS["wrist"].stall_torque == pytest.approx(0.475734)
