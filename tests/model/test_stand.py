"""The stand keyframe: soles exactly on the floor, and 10 s held by the robot's own servos."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from walker.model import FSR_SITES, JOINT_NAMES, stand_posture
from walker.model.nao_like_spec import FOOT_HEIGHT, STAND_HIP_HEIGHT
from walker.sim.mujoco_model import keyframe_data

G = 9.81


def _sensor(model, data, name):
    s = model.sensor(name)
    return data.sensordata[s.adr[0] : s.adr[0] + s.dim[0]]


def test_keyframe_puts_both_soles_flat_on_the_floor(mj_model):
    data = keyframe_data(mj_model, "stand")
    for site, y in (("l_sole", 0.05), ("r_sole", -0.05)):
        np.testing.assert_allclose(data.site(site).xpos, [0.0, y, 0.0], atol=1e-12)
        np.testing.assert_allclose(data.site(site).xmat.reshape(3, 3), np.eye(3), atol=1e-12)
    np.testing.assert_allclose(data.xquat[mj_model.body("torso").id], [1, 0, 0, 0], atol=0)
    # Hip joints at the walking height above the soles (HipPitch body = the hip point).
    assert data.xpos[mj_model.body("l_thigh").id][2] == pytest.approx(STAND_HIP_HEIGHT, abs=1e-12)
    com = data.subtree_com[mj_model.body("torso").id]
    assert 0.255 < com[2] < 0.27  # near the LIPM height 0.26 m
    # No drop and no penetration: the lowest points of both sole boxes sit exactly on z = 0.
    corners = np.array([[sx, sy, -1.0] for sx in (-1, 1) for sy in (-1, 1)])
    for geom in ("l_sole", "r_sole"):
        g = data.geom(geom)
        z = g.xpos[2] + (g.xmat.reshape(3, 3) @ (corners * mj_model.geom(geom).size).T)[2]
        np.testing.assert_allclose(z, 0.0, atol=1e-12)


def test_keyframe_equals_stand_posture_and_ctrl_holds_it(mj_model):
    key = mj_model.key("stand")
    q = stand_posture()
    assert set(q) == set(JOINT_NAMES)
    for name in JOINT_NAMES:
        joint = mj_model.joint(name)
        assert key.qpos[joint.qposadr[0]] == pytest.approx(q[name], abs=1e-11)
        assert joint.range[0] <= q[name] <= joint.range[1]
    for i in range(mj_model.nu):
        joint_id = mj_model.actuator_trnid[i, 0]
        assert key.ctrl[i] == pytest.approx(key.qpos[mj_model.jnt_qposadr[joint_id]], abs=0)
    assert q["LHipYawPitch"] == q["RHipYawPitch"]


@pytest.fixture(scope="module")
def stand_run(mj_model):
    """10 s in the stand keyframe at the model's 2 ms step, recording what the checks below need."""
    model, data = mj_model, keyframe_data(mj_model, "stand")
    torso = model.body("torso").id
    sole_geoms = {model.geom("l_sole").id, model.geom("r_sole").id}
    floor = model.geom("floor").id
    com0 = data.subtree_com[torso].copy()
    n = round(10.0 / model.opt.timestep)
    rec = {k: np.empty(n) for k in ("drift", "fsr", "contact_fz", "hyp", "tilt", "time")}
    other_contacts = set()
    for i in range(n):
        mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)  # sensors and contacts of the state after the step
        for c in data.contact[: data.ncon]:
            pair = {int(c.geom1), int(c.geom2)}
            if not (floor in pair and pair & sole_geoms):
                other_contacts.add((model.geom(c.geom1).name, model.geom(c.geom2).name))
        rec["drift"][i] = np.linalg.norm(data.subtree_com[torso] - com0)
        rec["fsr"][i] = sum(_sensor(model, data, s)[0] for s in FSR_SITES)
        rec["contact_fz"][i] = -sum(_sensor(model, data, f"{s}_foot_contact")[3] for s in "lr")
        rec["hyp"][i] = data.joint("LHipYawPitch").qpos[0] - data.joint("RHipYawPitch").qpos[0]
        rec["tilt"][i] = np.arccos(np.clip(data.xmat[torso][8], -1, 1))
        rec["time"][i] = data.time
    rec["other_contacts"] = other_contacts
    rec["warnings"] = [int(w.number) for w in data.warning]
    rec["weight"] = float(model.body_subtreemass[torso]) * -model.opt.gravity[2]
    rec["data"] = data
    return rec


def test_stand_stays_up_for_10_s_with_com_drift_below_5_mm(stand_run):
    assert sum(stand_run["warnings"]) == 0
    assert stand_run["time"][-1] == pytest.approx(10.0)
    assert stand_run["drift"].max() < 0.005
    assert stand_run["tilt"].max() < np.radians(1.0)


def test_stand_only_the_soles_touch_the_floor(stand_run):
    assert stand_run["other_contacts"] == set()


def test_stand_eight_fsrs_read_the_weight_within_2_percent(stand_run):
    settled = stand_run["fsr"][len(stand_run["fsr"]) // 10 :]  # after the first second
    weight = stand_run["weight"]
    assert weight == pytest.approx(5.30535 * G)
    assert np.all(np.abs(settled / weight - 1.0) < 0.02)
    # The FSRs see all of the foot contact force the per-foot contact sensors report.
    np.testing.assert_allclose(stand_run["fsr"], stand_run["contact_fz"], rtol=1e-9, atol=1e-9)


def test_stand_hip_yaw_pitch_coupling_holds(stand_run):
    assert np.abs(stand_run["hyp"]).max() < 1e-3


def test_each_sole_corner_contact_falls_in_exactly_one_fsr(mj_model, stand_run):
    """The four corner contacts of a flat sole box map one to one onto the foot's four FSR volumes."""
    data = stand_run["data"]
    seen = {}
    for c in data.contact[: data.ncon]:
        body = mj_model.geom_bodyid[c.geom2 if mj_model.geom(c.geom1).name == "floor" else c.geom1]
        side = "L" if mj_model.body(body).name == "l_foot" else "R"
        inside = []
        for name in FSR_SITES:
            if not name.startswith(side):
                continue
            site = data.site(name)
            local = site.xmat.reshape(3, 3).T @ (c.pos - site.xpos)
            if np.all(np.abs(local) <= mj_model.site(name).size):
                inside.append(name)
        assert len(inside) == 1, (c.pos, inside)
        seen[inside[0]] = seen.get(inside[0], 0) + 1
    assert seen == dict.fromkeys(FSR_SITES, 1)


def test_fsr_sites_lie_on_the_sole_plane_at_the_aldebaran_positions(mj_model):
    data = keyframe_data(mj_model, "stand")
    expected = {
        "LFsrFL": (0.07025, 0.0299),
        "LFsrRR": (-0.02965, -0.0191),
        "RFsrFR": (0.07025, -0.0299),
        "RFsrRL": (-0.03025, 0.0191),
    }
    for name, (x, y) in expected.items():
        foot = data.body("l_foot" if name[0] == "L" else "r_foot")
        local = foot.xmat.reshape(3, 3).T @ (data.site(name).xpos - foot.xpos)
        np.testing.assert_allclose(local, [x, y, -FOOT_HEIGHT], atol=1e-12)


@pytest.mark.parametrize("direction", [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0)])
def test_a_pushed_over_robot_lands_on_non_foot_geoms(mj_model, direction):
    """Fall detection relies on it: after a 4 N s push the robot lies on its body, not on its soles alone."""
    model, data = mj_model, keyframe_data(mj_model, "stand")
    torso = model.body("torso").id
    floor = model.geom("floor").id
    touched = set()
    dt = model.opt.timestep
    for i in range(round(3.0 / dt)):  # 3 s, pushed for the first 0.1 s
        data.xfrc_applied[torso, :2] = 40.0 * np.array(direction) if i < round(0.1 / dt) else 0.0
        mujoco.mj_step(model, data)
        touched |= {int(g) for c in data.contact[: data.ncon] for g in (c.geom1, c.geom2)}
    data.xfrc_applied[:] = 0.0
    body_geoms = {model.geom(i).name for i in touched} - {"floor", "l_sole", "r_sole"}
    assert floor in touched and body_geoms, body_geoms
    assert data.xpos[torso][2] < 0.15  # torso origin near the floor: fallen
    assert sum(int(w.number) for w in data.warning) == 0


@pytest.mark.parametrize("timestep", [0.002, 0.005])
def test_stand_holds_at_other_physics_timesteps(files, timestep):
    """The walker runs physics at 1 ms by default; the model (implicitfast) also stands at 2 ms and 5 ms."""
    from walker.sim.mujoco_model import load_mujoco

    model = load_mujoco(files)
    model.opt.timestep = timestep
    data = keyframe_data(model, "stand")
    torso = model.body("torso").id
    com0 = data.subtree_com[torso].copy()
    for _ in range(round(1.0 / timestep)):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    assert np.linalg.norm(data.subtree_com[torso] - com0) < 0.005
    fsr = sum(_sensor(model, data, s)[0] for s in FSR_SITES)
    assert fsr == pytest.approx(float(model.body_subtreemass[torso]) * G, rel=0.02)
    assert sum(int(w.number) for w in data.warning) == 0
