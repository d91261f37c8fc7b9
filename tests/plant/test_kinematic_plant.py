"""The kinematic plant: the walker driven through its sensor/command interface by a loop without MuJoCo."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from walker.control import WalkingController
from walker.errors import ConfigError
from walker.gait import WalkCommand
from walker.interfaces import JointCommand
from walker.kinematics import IKTarget, WholeBodyIK
from walker.plant import KinematicPlant, run_kinematic, walker_config
from walker.plant.kinematic import _weights
from walker.robots import load_robot

ROOT = Path(__file__).resolve().parents[2]

WALK = """
import json, sys
import numpy as np
from walker.control import WalkingController
from walker.robots import load_robot
from walker.gait import WalkCommand
from walker.plant import KinematicPlant, run_kinematic, walker_config

setup = load_robot("nao_like").setup
plan = setup.plan_walk(WalkCommand(speed_x=0.05, step_duration=1.0), 6.0)
config = walker_config()
plant = KinematicPlant(setup, config.control_dt)
log = run_kinematic(WalkingController(setup, plan, config), plant, 7.0)  # 1 s to settle after the last step
late = log["t"] >= 0.3  # after the start: the stand's CoM is 6.6 mm ahead of the first reference ZMP
err = np.hypot(log["zmp_true_x"] - log["zmp_ref_x"], log["zmp_true_y"] - log["zmp_ref_y"])[late]
# the walker's own ZMP (FSRs) and CoM (encoders + IMU) of tick k are of the plant's state of tick k - 1
def late_error(measured, true):
    return max(np.abs(log[measured + a][1:] - log[true + a][:-1]).max() for a in "xy")
zmp_est, com_est = late_error("zmp_", "zmp_true_"), late_error("com_odo_", "com_true_")
print(json.dumps({
    "mujoco": sorted(m for m in sys.modules if m == "mujoco" or m.startswith("mujoco.")),
    "ticks": int(len(log["t"])),
    "zmp_median": float(np.median(err)), "zmp_max": float(err.max()),
    "zmp_estimate": float(zmp_est), "com_estimate": float(com_est),
    "tipping": float(log["tipping"][-1]),
    "travel": float(log["com_true_x"][-1] - log["com_true_x"][0]),
    "settled": [float(log["com_true_" + a][-1] - log["zmp_ref_" + a][-1]) for a in "xy"],
    "anchor_switches": int(np.abs(np.diff(log["anchor_left"])).sum()),
}))
"""


def test_the_walker_walks_on_a_plant_without_mujoco():
    """The whole walker (estimation, observer, preview control, feet, IK) closes its loop on the kinematic plant
    in a process that never imports MuJoCo: the interface is all it needs. On exact sensors the plant's ZMP
    follows the reference within millimetres, and the walker's FSR ZMP and leg-odometry CoM reproduce the plant's
    truth."""
    out = subprocess.run([sys.executable, "-c", WALK], cwd=ROOT, capture_output=True, text=True, check=True)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["mujoco"] == []
    assert r["ticks"] == 700
    # measured: median 0.2 mm, max 4 mm (at the weight transfers)
    assert r["zmp_median"] < 1e-3 and r["zmp_max"] < 8e-3, r
    # the FSR readings carry the plant's ZMP (bilinear weights on the corner points) and the encoders and the IMU
    # its CoM, both to the IK's sole error: the walker takes its support sole at the plan's pose, the plant where
    # the IK put it (measured 1.0 um for both)
    assert r["zmp_estimate"] < 1e-5, r
    assert r["com_estimate"] < 1e-5, r
    assert r["tipping"] == 0.0
    # it walked (the stand's CoM is 6.6 mm ahead of its first reference: 43 mm of CoM for 50 mm of footsteps) and
    # ended standing over its last reference
    assert r["travel"] > 0.04 and np.abs(r["settled"]).max() < 1e-3, r
    assert r["anchor_switches"] >= 4  # the weight went from foot to foot at every step


@pytest.fixture(scope="module")
def setup():
    return load_robot("nao_like").setup


def _stand_command(setup) -> JointCommand:
    return JointCommand(setup.kinematics.joint_names, setup.q_stand[7:].copy())


def test_at_rest_the_sensors_read_the_weight_under_the_com(setup):
    plant = KinematicPlant(setup, 0.01)
    for _ in range(3):
        state = plant.apply(_stand_command(setup))
    rec = plant.record()
    weight = setup.kinematics.mass * 9.81
    assert float(rec.fsr_left.sum() + rec.fsr_right.sum()) == pytest.approx(weight, rel=1e-12)
    assert np.allclose(state.zmp, state.com[:2], atol=1e-12)
    assert np.allclose(rec.imu_gyro, 0.0, atol=1e-12) and np.allclose(rec.dq, 0.0, atol=1e-12)
    R = pin.Quaternion(rec.imu_quat[0], *rec.imu_quat[1:]).toRotationMatrix()
    assert np.allclose(R @ rec.imu_acc, [0.0, 0.0, 9.81], atol=1e-9)  # the specific force of standing still
    assert rec.t == pytest.approx(plant.t - 0.01)  # one tick old
    assert state.contact == {"left": True, "right": True}


def test_lifting_a_foot_rolls_the_robot_onto_the_other_without_a_jump(setup):
    """The anchor starts on the left foot; an IK target lifting it makes the right foot the anchor, the left
    sole rises, and the CoM moves only as the joints do (no jump at the switch)."""
    plant = KinematicPlant(setup, 0.01)
    ik = WholeBodyIK(setup.kinematics, setup.ik_config(5), setup.q_stand.copy())
    soles = setup.sole_positions()
    com = setup.com()
    coms, anchors = [], []

    def smooth(s: float) -> float:
        s = min(max(s, 0.0), 1.0)
        return s * s * (3.0 - 2.0 * s)

    for k in range(110):
        # the CoM over the right sole within 0.6 s (its ZMP stays between the feet), then the left foot up 2 cm
        shift = -(soles["left"][1] - soles["right"][1]) / 2.0 * smooth(k / 60.0)
        lift = 0.02 * smooth((k - 70) / 30.0)
        target = IKTarget(
            com=np.array([com[0], com[1] + shift, com[2]]),
            left_sole=pin.SE3(np.eye(3), soles["left"] + [0.0, 0.0, lift]),
            right_sole=pin.SE3(np.eye(3), soles["right"]),
        )
        result = ik.solve(target)
        state = plant.apply(JointCommand(setup.kinematics.joint_names, result.joint_targets))
        coms.append(state.com.copy())
        anchors.append(state.anchor)
    assert anchors[0] == "left" and anchors[-1] == "right"
    assert state.contact == {"left": False, "right": True}
    assert state.soles["left"].translation[2] == pytest.approx(0.02, abs=1e-3)
    assert state.soles["right"].translation[2] == pytest.approx(0.0, abs=1e-9)
    steps = np.linalg.norm(np.diff(np.array(coms), axis=0), axis=1)
    assert steps.max() < 0.002  # the sideways shift's 1.3 mm per tick at most: no jump at the switch
    assert plant.tipping == 0


@pytest.mark.parametrize(
    "points",
    [
        np.array([[0.07, 0.03], [0.07, -0.02], [-0.03, 0.03], [-0.03, -0.02]]),  # a rectangle (FL, FR, RL, RR)
        np.array([[0.07, 0.025], [0.06, -0.02], [-0.03, 0.03], [-0.04, -0.015]]),  # the real Nao's: not one
    ],
)
def test_fsr_weights_put_the_centre_of_pressure_where_asked(points):
    for p in ([0.0, 0.0], [0.05, 0.01], [-0.02, -0.01]):
        w, clipped = _weights(points, np.array(p))
        assert not clipped
        assert (w >= 0.0).all() and w.sum() == pytest.approx(1.0, abs=1e-12)
        assert np.allclose(w @ points, p, atol=1e-12)
    w, clipped = _weights(points, np.array([0.2, 0.0]))  # beyond the toes: clipped to the front edge
    assert clipped and (w >= 0.0).all() and w.sum() == pytest.approx(1.0)
    assert (w @ points)[0] <= points[:, 0].max() + 1e-12


def test_the_plant_is_deterministic(setup):
    def run():
        plan = setup.plan_walk(WalkCommand(speed_x=0.05, step_duration=0.5), 2.6, t_start=0.2)
        config = walker_config()
        return run_kinematic(WalkingController(setup, plan, config), KinematicPlant(setup, config.control_dt), 2.6)

    a, b = run(), run()
    assert list(a) == list(b)
    for key in a:
        assert np.array_equal(a[key], b[key], equal_nan=True), key


def test_bad_input_is_named(setup):
    with pytest.raises(ConfigError, match="plant.dt"):
        KinematicPlant(setup, 0.2)
    q = setup.q_stand.copy()
    q[2] += 0.05
    with pytest.raises(ConfigError, match="both soles flat on the floor"):
        KinematicPlant(setup, 0.01, q=q)
    plant = KinematicPlant(setup, 0.01)
    names = setup.kinematics.joint_names
    with pytest.raises(ConfigError, match=names[0]):
        plant.apply(JointCommand(names[1:], setup.q_stand[8:].copy()))
    bad = setup.q_stand[7:].copy()
    bad[3] = np.nan
    with pytest.raises(ConfigError, match="non-finite targets .*" + names[3]):
        plant.apply(JointCommand(names, bad))
    with pytest.raises(ConfigError, match="duration"):
        run_kinematic(None, plant, 0.0)  # type: ignore[arg-type]
    plan = setup.plan_walk(WalkCommand(speed_x=0.05, step_duration=0.5), 2.6, t_start=0.2)
    controller = WalkingController(setup, plan, walker_config(control_dt=0.02))
    with pytest.raises(ConfigError, match="every 0.02 s but the plant every plant.dt = 0.01 s"):
        run_kinematic(controller, plant, 1.0)


def _walker(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Run ``python -m walker ARGS`` in a process of its own, with this checkout's walker on the path."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "walker", *args]
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, check=check)


def test_the_kinematic_walk_preset_runs_without_mujoco(tmp_path):
    """``walker walk --scenario kinematic-walk``: the walker on a plant of its own, and MuJoCo never imported."""
    out = _walker(
        "walk", "--scenario", "kinematic-walk", "--duration", "4.5", "--step-duration", "0.5", "--out", str(tmp_path)
    )
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["mujoco_imported"] is False and summary["plant"] == "kinematic", out.stdout
    assert summary["tipping_ticks"] == 0 and summary["status"] == "completed"
    assert summary["median_zmp_error_m"] < 1e-3 and summary["steps"] >= 3
    assert (tmp_path / "zmp.png").stat().st_size > 10_000
    short = _walker("walk", "--scenario", "kinematic-walk", "--duration", "0.5", "--out", str(tmp_path), check=False)
    assert short.returncode == 2 and "duration" in short.stderr and "valid range" in short.stderr, short.stderr


def test_the_same_walker_walks_talos():
    """Robot-agnostic beyond the IK: the walker, unchanged, walks example-robot-data's Talos (90 kg, CoM at
    0.88 m) on the kinematic plant, from its description (models/talos), with the settings and walk limits
    derived from it."""
    robot = load_robot("talos")
    setup = robot.setup
    kin = setup.kinematics
    kin.update(setup.q_stand)
    for name in (setup.frames.left_sole, setup.frames.right_sole):  # the stand: soles flat at z = 0
        M = kin.placement(name)
        assert abs(M.translation[2]) < 1e-6 and np.linalg.norm(pin.log3(M.rotation)) < 1e-9
    soles = setup.sole_positions()
    width = float(soles["left"][1] - soles["right"][1])
    command = WalkCommand(speed_x=0.15, step_duration=0.8, step_width=width, limits=robot.extras.walk_limits())
    plan = setup.plan_walk(command, 6.0)
    fields = robot.extras.settings.walker_config_fields()
    config = walker_config(**{k: v for k, v in fields.items() if k != "foot_mass"})
    plant = KinematicPlant(setup, config.control_dt)
    log = run_kinematic(WalkingController(setup, plan, config), plant, 6.5)
    late = log["t"] >= 0.1
    err = np.hypot(log["zmp_true_x"] - log["zmp_ref_x"], log["zmp_true_y"] - log["zmp_ref_y"])[late]
    # measured: median 0.7 mm, largest 16 mm (at the start: the stand's CoM is off the first reference)
    assert np.median(err) < 1.5e-3 and err.max() < 0.025
    assert plant.tipping == 0
    com_error = max(np.abs(log["com_odo_" + a][1:] - log["com_true_" + a][:-1]).max() for a in "xy")
    assert com_error < 2e-4
    assert log["com_true_x"][-1] - log["com_true_x"][0] > 0.3  # 0.15 m/s with 0.8 s steps: 0.35 m in the plan
    assert np.abs([log["com_true_" + a][-1] - log["zmp_ref_" + a][-1] for a in "xy"]).max() < 2e-3


def test_a_sensor_model_between_plant_and_walker_delays_what_it_sees(setup):
    """``run_kinematic(..., sensors=DelayedNoisySensors(...).push)``: exact sensors 2 frames late on top of the
    plant's one reach the walker 3 frames after the plant's state; noisy ones scatter around it."""
    from walker.sim.sensor_model import DelayedNoisySensors, SensorModel

    plan = setup.plan_walk(WalkCommand(speed_x=0.05, step_duration=0.5), 2.6, t_start=0.2)
    logs = {}
    for name, model in (("exact", SensorModel.ideal(delay_frames=2)), ("noisy", SensorModel(delay_frames=2))):
        config = walker_config(sensor_delay_frames=3)
        plant = KinematicPlant(setup, config.control_dt)
        sensors = DelayedNoisySensors(model, seed=0).push
        logs[name] = run_kinematic(WalkingController(setup, plan, config), plant, 2.6, sensors=sensors)
    exact, noisy = logs["exact"], logs["noisy"]
    for a in "xy":
        assert np.abs(exact[f"zmp_{a}"][3:] - exact[f"zmp_true_{a}"][:-3]).max() < 1e-5
        scatter = noisy[f"zmp_{a}"][3:] - noisy[f"zmp_true_{a}"][:-3]
        assert 5e-5 < np.std(scatter) < 2e-3  # the sensor noise through the ZMP estimate: measured 0.2 mm
    err = np.hypot(exact["zmp_true_x"] - exact["zmp_ref_x"], exact["zmp_true_y"] - exact["zmp_ref_y"])
    assert np.median(err[exact["t"] >= 0.3]) < 2e-3 and exact["tipping"][-1] == 0


def test_the_error_budget_separates_controller_physics_and_noise(tmp_path):
    """``walker zmp-budget`` (short runs, one seed): the walker's own error on the kinematic plant is
    well below MuJoCo's, and the Nao sensor noise, harmless in MuJoCo, shows on the ideal servos."""
    out = tmp_path / "budget.md"
    _walker("zmp-budget", "--duration", "5.5", "--seeds", "0", "--out", str(out))
    rows = {}
    for line in out.read_text().splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 6 and cells[0] != "gait" and not cells[0].startswith("---"):
            rows[(cells[0], cells[1])] = [float(c) for c in cells[2:]]
    gaits = {g for g, _ in rows}
    assert len(gaits) == 3 and len(rows) == 18
    for g in gaits:
        kin, kin_noisy = rows[(g, "kinematic, exact")], rows[(g, "kinematic, Nao sensors")]
        mj, mj_noisy = rows[(g, "MuJoCo, exact")], rows[(g, "MuJoCo, Nao sensors")]
        assert kin[0] < 0.5 * mj[0]  # medians: the controller's own share is small
        assert kin_noisy[0] > 5 * kin[0]  # the noise on ideal servos
        # ... in MuJoCo it adds a fifth of that at most (5.5 s runs: up to 0.8 mm; 20 s runs: nothing)
        assert mj_noisy[0] - mj[0] < 0.2 * (kin_noisy[0] - kin[0])
        assert abs(mj[2] - mj[0]) < 0.3 * mj[0]  # the contact CoP in the plan's frame agrees with the FSRs
        lag, lag_noisy = rows[(g, "kinematic + servo lag, exact")], rows[(g, "kinematic + servo lag, Nao sensors")]
        assert kin[0] < lag[0] < 1.5 * mj[0]  # the servos' lag: a large part of the physics' share
        assert lag_noisy[0] < kin_noisy[0]  # ... and it low-passes the noise
    assert "encoder quantisation only" in out.read_text()


def test_first_order_servos_lag_a_ramp_by_their_time_constant(setup):
    """``servo_time_constants``: a joint ramped at a constant rate settles tau * rate behind its target (the
    exact first-order response over each tick's linear ramp); tau = 0 is an ideal joint; bad shapes are named."""
    lags = setup.servo_lags()
    names = setup.kinematics.joint_names
    i, j = names.index("LKneePitch"), names.index("HeadYaw")
    lags[j] = 0.0
    plant = KinematicPlant(setup, 0.01, servo_time_constants=lags)
    rate = 0.2  # [rad/s]
    q0 = setup.q_stand[7:].copy()
    for k in range(1, 41):
        target = q0.copy()
        target[[i, j]] += rate * 0.01 * k
        plant.apply(JointCommand(names, target))  # plant.q: the newest configuration (its state is a tick older)
    assert lags[i] == pytest.approx(0.0144, abs=1e-3)
    assert target[i] - plant.q[7 + i] == pytest.approx(lags[i] * rate, rel=1e-6)  # settled: 40 ticks >> 14 ms
    assert plant.q[7 + j] == target[j]  # tau = 0: ideal
    rhyp, lhyp = names.index("RHipYawPitch"), names.index("LHipYawPitch")
    assert lags[rhyp] == lags[lhyp] > 0.0  # the coupled joint takes its driver's lag
    with pytest.raises(ConfigError, match="servo_time_constants needs"):
        KinematicPlant(setup, 0.01, servo_time_constants=np.ones(3))


def test_a_signal_that_appears_later_is_nan_before(setup):
    plan = setup.plan_walk(WalkCommand(speed_x=0.05, step_duration=0.5), 2.6, t_start=0.2)
    walker = WalkingController(setup, plan, walker_config())

    class Late:
        dt = walker.dt

        def step(self, record):
            command = walker.step(record)
            if walker.k > 5:
                command.info["late_signal"] = 1.0
            return command

    log = run_kinematic(Late(), KinematicPlant(setup, 0.01), 0.2)
    assert np.isnan(log["late_signal"][:5]).all() and (log["late_signal"][5:] == 1.0).all()
    assert len(log["late_signal"]) == len(log["t"]) == 20
