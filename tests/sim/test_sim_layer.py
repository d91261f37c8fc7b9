"""Simulator side on a tiny biped: sensors, truth, delay and noise, pushes, falls, divergence, the closed loop."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from walker.errors import ConfigError, ModelError
from walker.interfaces import JointCommand, SensorRecord, new_sensor_record
from walker.sim.closed_loop import LoopConfig, run_closed_loop
from walker.sim.monitors import DivergenceMonitor, FallCriteria, FallDetector
from walker.sim.mujoco_sensors import MujocoSensors
from walker.sim.push import Push, PushInjector
from walker.sim.sensor_model import DelayedNoisySensors, SensorModel, quat_mul

G = 9.81
TINY_FALL = FallCriteria(min_torso_height=0.02)  # the tiny biped torso stands 0.05 m high


class Hold:
    """Holds every joint at zero and remembers what it saw."""

    def __init__(self, names=("LAnkleRoll", "RAnkleRoll")):
        self.names = tuple(names)
        self.seen: list[SensorRecord] = []

    def step(self, record: SensorRecord) -> JointCommand:
        self.seen.append(record)
        return JointCommand(self.names, np.zeros(len(self.names)), {"seen_t": record.t})


def _settled(model, seconds=1.0):
    data = mujoco.MjData(model)
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
    mujoco.mj_step1(model, data)
    return data


def test_standing_sensors_read_weight_and_truth_cop(tiny_model):
    data = _settled(tiny_model)
    s = MujocoSensors(tiny_model)
    rec, truth = s.read(data), s.truth(data)
    mg = tiny_model.body_subtreemass[1] * G
    assert rec.fsr_left.sum() + rec.fsr_right.sum() == pytest.approx(mg, rel=1e-6)
    assert truth.foot_force.sum() == pytest.approx(mg, rel=1e-6)
    # symmetric stance: the true CoP lies under the CoM, midway between the feet
    assert np.allclose(truth.zmp, truth.com[:2], atol=1e-6)
    assert np.allclose(truth.foot_cop[:, 1], [0.05, -0.05], atol=1e-5)
    assert rec.joint_names == ("LAnkleRoll", "RAnkleRoll")
    assert np.allclose(rec.q, data.qpos[7:9]) and np.allclose(rec.imu_acc, [0, 0, G], atol=1e-6)
    # the log row's float values are truth()'s numbers
    com, zmp, forces = s.truth_values(data)
    assert com == truth.com.tolist() and zmp == truth.zmp.tolist() and forces == truth.foot_force.tolist()
    data.sensordata[s._contact_take[:5]] = 0.0  # the left foot in the air: its CoP is NaN, the ZMP the right CoP
    truth, (com, zmp, forces) = s.truth(data), s.truth_values(data)
    assert np.isnan(truth.foot_cop[0]).all() and zmp == truth.zmp.tolist() and forces == truth.foot_force.tolist()


def test_missing_sensor_names_the_sensor():
    xml = (
        "<mujoco><worldbody><body name='torso'><freejoint/><geom size='0.1'/><body>"
        "<joint name='J' type='hinge'/><geom size='0.05'/></body></body></worldbody></mujoco>"
    )
    with pytest.raises(ModelError, match="no sensor named 'J_pos'"):
        MujocoSensors(mujoco.MjModel.from_xml_string(xml))


def _record(t: float) -> SensorRecord:
    return SensorRecord(
        t,
        ("A",),
        np.array([0.1]),
        np.zeros(1),
        np.array([1.0, 0, 0, 0]),
        np.zeros(3),
        np.array([0, 0, G]),
        np.full(4, 5.0),
        np.full(4, 5.0),
    )


def test_new_sensor_record_equals_the_dataclass_construction():
    # new_sensor_record sets the instance dictionary directly: it must name every field, in order, and there
    # must be no __post_init__ it would skip
    fields = [f.name for f in dataclasses.fields(SensorRecord)]
    values = [0.25, ("A", "B"), *(np.arange(k, dtype=float) for k in (2, 2, 4, 3, 3, 4, 4))]
    fast, plain = new_sensor_record(*values), SensorRecord(*values)
    assert type(fast) is SensorRecord and not hasattr(SensorRecord, "__post_init__")
    assert list(vars(fast)) == list(vars(plain)) == fields
    assert all(getattr(fast, f) is v for f, v in zip(fields, values, strict=True))
    assert repr(fast) == repr(plain) and dataclasses.replace(fast, t=1.0).t == 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.t = 1.0  # type: ignore[misc]


def test_delay_returns_the_record_from_n_frames_ago():
    sensors = DelayedNoisySensors(SensorModel.ideal(delay_frames=3), seed=0)
    seen = [sensors.push(_record(0.01 * k)).t for k in range(6)]
    assert seen == pytest.approx([0.0, 0.0, 0.0, 0.0, 0.01, 0.02])


def test_noise_is_seeded_and_physical():
    model = SensorModel(delay_frames=0, joint_noise=0.01, fsr_noise=1.0)
    a = [DelayedNoisySensors(model, seed=7).push(_record(0.0)) for _ in range(2)]
    b = DelayedNoisySensors(model, seed=8).push(_record(0.0))
    assert np.array_equal(a[0].q, a[1].q) and np.array_equal(a[0].fsr_left, a[1].fsr_left)
    assert not np.array_equal(a[0].q, b.q)
    assert np.linalg.norm(a[0].imu_quat) == pytest.approx(1.0)
    assert np.all(a[0].fsr_left >= 0)
    res = np.deg2rad(0.1)
    assert np.allclose(a[0].q / res, np.round(a[0].q / res))


def test_sensor_model_rejects_bad_values():
    with pytest.raises(ConfigError, match=r"sensors.delay_frames = -1 .*valid range is \[0, 50\]"):
        SensorModel(delay_frames=-1)
    with pytest.raises(ConfigError, match="must be an integer"):
        SensorModel(delay_frames=1.5)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="sensors.fsr_noise"):
        SensorModel(fsr_noise=-0.1)


def test_push_delivers_exactly_its_impulse_and_torque():
    xml = """<mujoco><option gravity="0 0 0" timestep="0.002" integrator="implicitfast"/><worldbody>
      <body name="box"><freejoint/><geom type="box" size="0.1 0.1 0.1" mass="2"/></body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    push = Push(force=100.0, direction=90.0, duration=0.01, t_start=0.004, body="box", point=(0.0, 0.0, 0.1))
    inj = PushInjector(model, [push])
    for _ in range(20):
        inj.apply(data)
        mujoco.mj_step(model, data)
    assert push.impulse == pytest.approx(1.0)
    # linear momentum m v equals the impulse, along +y (90 deg = left)
    assert data.qvel[:3] * 2.0 == pytest.approx([0.0, 1.0, 0.0], abs=1e-9)
    # a push 0.1 m above the CoM spins the box about -x: angular impulse r x J = (0,0,0.1) x (0,1,0) = (-0.1,0,0)
    inertia = model.body_inertia[1]
    # (to 1e-3: the lever arm turns with the box during the 10 ms push)
    assert data.qvel[3] * inertia[0] == pytest.approx(-0.1, rel=1e-3)
    assert np.all(data.xfrc_applied == 0.0)


def test_push_injector_windows_equal_each_push_and_clear_equals_an_idle_apply(tiny_model):
    pushes = [
        Push(force=10, direction=0, duration=0.01, t_start=0.004),
        Push(force=5, direction=90, duration=0.003, t_start=0.1, body="l_foot"),
    ]
    inj = PushInjector(tiny_model, pushes)
    edges = [t + d for p in pushes for t in (p.t_start, p.t_end) for d in (-2e-12, -1e-12, 0.0, 1e-12)]
    for t in [*np.arange(0.0, 0.12, 0.001).tolist(), *edges]:
        assert inj.active(t) == any(p.active(t) for p in pushes), t
    # stepping with clear() whenever no push acts leaves xfrc_applied as apply() every step does
    a, b = mujoco.MjData(tiny_model), mujoco.MjData(tiny_model)
    inj_a, inj_b = PushInjector(tiny_model, pushes), PushInjector(tiny_model, pushes)
    for _ in range(60):
        inj_a.apply(a)
        if inj_b.active(b.time):
            inj_b.apply(b)
        else:
            inj_b.clear(b)
        assert np.array_equal(a.xfrc_applied, b.xfrc_applied)
        mujoco.mj_step(tiny_model, a)
        mujoco.mj_step(tiny_model, b)
    assert np.array_equal(a.qpos, b.qpos) and np.all(b.xfrc_applied == 0.0)


def test_push_validation_and_unknown_body(tiny_model):
    with pytest.raises(ConfigError, match=r"push.duration = -0.1 s is out of range; valid range is \(0, 10\] s"):
        Push(force=10, direction=0, duration=-0.1, t_start=1)
    with pytest.raises(ConfigError, match="push.direction must be a number, got 'left'"):
        Push(force=10, direction="left", duration=0.1, t_start=1)  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="push.body = 'pelvis' is not a body of the model; valid bodies: torso"):
        PushInjector(tiny_model, [Push(force=10, direction=0, duration=0.1, t_start=1, body="pelvis")])


def test_closed_loop_delay_timing_and_log(tiny_model):
    data = mujoco.MjData(tiny_model)
    ctrl = Hold()
    res = run_closed_loop(
        tiny_model,
        data,
        ctrl,
        config=LoopConfig(duration=0.5),
        sensor_model=SensorModel.ideal(delay_frames=3),
        seed=0,
        fall=TINY_FALL,
    )
    assert res.status == "ok" and len(res.columns["t"]) == 50
    t = res.columns["t"]
    assert np.allclose(np.diff(t), 0.01)
    # the controller at tick k saw the sensors of tick k - 3
    assert np.allclose(res.columns["seen_t"][3:], t[:-3])
    for key in ("zmp_true_x", "com_true_z", "foot_left_y", "push_fx"):
        assert key in res.columns


def test_closed_loop_is_deterministic(tiny_model):
    logs = []
    for _ in range(2):
        data = mujoco.MjData(tiny_model)
        res = run_closed_loop(
            tiny_model,
            data,
            Hold(),
            config=LoopConfig(duration=0.3),
            sensor_model=SensorModel(),
            seed=3,
            pushes=(Push(force=20, direction=45, duration=0.05, t_start=0.1),),
            fall=TINY_FALL,
        )
        logs.append(res.columns)
    assert all(np.array_equal(logs[0][k], logs[1][k], equal_nan=True) for k in logs[0])


def test_fall_is_detected_and_named(tiny_model):
    data = mujoco.MjData(tiny_model)
    res = run_closed_loop(
        tiny_model,
        data,
        Hold(),
        config=LoopConfig(duration=3.0),
        sensor_model=SensorModel.ideal(),
        seed=0,
        pushes=(Push(force=300, direction=0, duration=0.05, t_start=0.2, point=(0, 0, 0.1)),),
        fall=TINY_FALL,
    )
    assert res.status == "fell", res.reason
    assert "torso_box" in res.reason or "tilt" in res.reason or "height" in res.reason
    assert res.t_end < 3.0


def test_fall_criteria_body_contact(tiny_model):
    data = mujoco.MjData(tiny_model)
    data.qpos[3:7] = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0]  # on its side
    mujoco.mj_forward(tiny_model, data)
    det = FallDetector(tiny_model, FallCriteria(min_torso_height=0.0, max_tilt=np.pi))
    for _ in range(200):
        mujoco.mj_step(tiny_model, data)
    assert det.check(data) == "body 'torso' touched the floor"


def test_divergence_is_detected(tiny_model):
    data = mujoco.MjData(tiny_model)
    mon = DivergenceMonitor(data)
    mujoco.mj_step(tiny_model, data)
    assert mon.check(data) is None
    data.qvel[:] = 1e12
    mujoco.mj_step(tiny_model, data)
    assert "BADQVEL" in (mon.check(data) or "") or "backwards" in (mon.check(data) or "")


def test_each_bad_warning_is_named_the_first_in_order_and_nan_in_the_state_too(tiny_model):
    w = mujoco.mjtWarning
    for bumped, named in (
        ((w.mjWARN_BADQACC,), "BADQACC"),
        ((w.mjWARN_BADQVEL,), "BADQVEL"),
        ((w.mjWARN_BADQACC, w.mjWARN_BADQPOS), "BADQPOS"),
    ):
        data = mujoco.MjData(tiny_model)
        mon = DivergenceMonitor(data)
        mujoco.mj_step(tiny_model, data)
        assert mon.check(data) is None
        for b in bumped:
            data.warning.number[int(b)] += 1
        mujoco.mj_step(tiny_model, data)
        assert mon.check(data) == f"MuJoCo warning {named} at t = {data.time:.4f} s (state reset by the simulator)"
    data = mujoco.MjData(tiny_model)
    mon = DivergenceMonitor(data)
    mujoco.mj_step(tiny_model, data)
    data.qvel[2] = np.nan
    assert mon.check(data) == f"NaN or inf in the state at t = {data.time:.4f} s"


def test_nan_command_ends_the_run_as_diverged(tiny_model):
    class NaNController(Hold):
        def step(self, record):
            cmd = super().step(record)
            return dataclasses.replace(cmd, q_target=np.array([np.nan, 0.0])) if record.t > 0.1 else cmd

    res = run_closed_loop(
        tiny_model,
        mujoco.MjData(tiny_model),
        NaNController(),
        config=LoopConfig(duration=1.0),
        sensor_model=SensorModel.ideal(),
        seed=0,
        fall=TINY_FALL,
    )
    assert res.status == "diverged" and "['LAnkleRoll']" in res.reason


def test_physics_divergence_mid_tick_ends_the_run_at_that_tick(tiny_model):
    # The loop checks once per tick, after its steps: a reset in the tick's second step must still end the run
    # there, with the warning's name, the rows up to that tick and t_end at the tick's start.
    data = mujoco.MjData(tiny_model)

    class Blowup(Hold):
        def step(self, record):
            if abs(record.t - 0.1) < 1e-9:
                data.qvel[:] = 1e12  # after mj_step1 of the tick: the step integrates it, the next one resets
            return super().step(record)

    res = run_closed_loop(
        tiny_model,
        data,
        Blowup(),
        config=LoopConfig(physics_dt=0.002, duration=1.0),
        sensor_model=SensorModel.ideal(),
        seed=0,
        fall=TINY_FALL,
    )
    assert res.status == "diverged"
    assert res.reason.startswith("MuJoCo warning BADQ") and res.reason.endswith("(state reset by the simulator)")
    assert len(res.columns["t"]) == 11 and res.columns["t"][-1] == pytest.approx(0.1)
    assert res.t_end == pytest.approx(0.1)


def test_divergence_checked_once_per_tick_sees_a_reset_by_the_time_it_left(tiny_model):
    # The first tick of a run, with a counter already at 1 (a reset leaves it at 1 again): time after the tick
    # is still above the last check's, 0, but short of the tick's ten steps.
    dt = tiny_model.opt.timestep
    w = int(mujoco.mjtWarning.mjWARN_BADQVEL)
    for blowup in (None, 2):
        data = mujoco.MjData(tiny_model)
        data.warning.number[w] = 1
        forwards, per_tick = DivergenceMonitor(data), DivergenceMonitor(data)
        for i in range(10):
            if i == blowup:
                data.qvel[:] = 1e12  # this step resets (time 0), then integrates once from qpos0
            mujoco.mj_step(tiny_model, data)
        assert data.warning.number[w] == 1
        assert forwards.check(data) is None  # time only has to move forwards: blind to this reset
        reason = per_tick.check(data, 9.5 * dt)
        if blowup is None:
            assert reason is None
        else:
            assert data.time == pytest.approx(8 * dt)
            assert reason == f"simulation time ran backwards or stalled (0.0000 s -> {8 * dt:.4f} s)"


def test_loop_config_validation():
    with pytest.raises(ConfigError, match="whole multiple"):
        LoopConfig(physics_dt=0.003, control_dt=0.01)
    with pytest.raises(ConfigError, match=r"sim.physics_dt = 0.02 s is out of range"):
        LoopConfig(physics_dt=0.02)


def test_targets_are_ramped_over_the_control_period(tiny_model):
    class StepTarget(Hold):
        def step(self, record):
            cmd = super().step(record)
            return dataclasses.replace(cmd, q_target=np.full(2, 0.2 if record.t >= 0.05 else 0.0))

    ctrl, speed = {}, {}
    for interp in (True, False):
        data = mujoco.MjData(tiny_model)
        seen: list[tuple[float, float]] = []
        # record every physics step where it integrates (mj_step, or the mj_step2 of a split step): ctrl then holds
        # what the step applies
        originals = (mujoco.mj_step, mujoco.mj_step2)

        def spy(original, seen=seen):
            def stepped(m, d):
                seen.append((float(d.ctrl[0]), abs(float(d.qvel[6]))))
                return original(m, d)

            return stepped

        mujoco.mj_step, mujoco.mj_step2 = (spy(f) for f in originals)
        try:
            run_closed_loop(
                tiny_model,
                data,
                StepTarget(),
                config=LoopConfig(physics_dt=0.002, duration=0.1, interpolate_targets=interp),
                sensor_model=SensorModel.ideal(),
                seed=0,
                fall=TINY_FALL,
            )
        finally:
            mujoco.mj_step, mujoco.mj_step2 = originals
        assert len(seen) == 50  # 0.1 s at 2 ms
        ctrl[interp] = np.array([c for c, _ in seen])
        speed[interp] = max(v for _, v in seen)
    stepped, ramped = ctrl[False], ctrl[True]
    first = int(np.argmax(stepped > 0))  # the substep where the new target arrives
    assert stepped[first] == pytest.approx(0.2)
    # ramped: 0.2 / 5 more per 2 ms substep, reaching 0.2 at the end of the 10 ms period
    assert ramped[first : first + 5] == pytest.approx([0.04, 0.08, 0.12, 0.16, 0.2])
    assert speed[True] < speed[False]


def _noisy_reference(model: SensorModel, seed: int, records: list[SensorRecord]) -> list[SensorRecord]:
    """The sensor noise drawn field by field with one ``normal()`` call each (the plain form of the fast path)."""
    rng = np.random.default_rng(seed)
    out = []
    for r in records:
        q = r.q + rng.normal(0.0, model.joint_noise, r.q.shape) if model.joint_noise else r.q.copy()
        if model.joint_resolution:
            q = np.round(q / model.joint_resolution) * model.joint_resolution
        quat = r.imu_quat
        if model.orientation_noise:
            v = rng.normal(0.0, model.orientation_noise, 3)
            angle = float(np.linalg.norm(v))
            dq = np.concatenate(([np.cos(angle / 2)], np.sin(angle / 2) * (v / angle)))
            quat = quat_mul(quat, dq)
        out.append(
            dataclasses.replace(
                r,
                q=q,
                imu_quat=quat,
                imu_gyro=r.imu_gyro + rng.normal(0.0, model.gyro_noise, 3),
                imu_acc=r.imu_acc + rng.normal(0.0, model.acc_noise, 3),
                fsr_left=np.maximum(r.fsr_left + rng.normal(0.0, model.fsr_noise, 4), 0.0),
                fsr_right=np.maximum(r.fsr_right + rng.normal(0.0, model.fsr_noise, 4), 0.0),
            )
        )
    return out


@pytest.mark.parametrize(
    "model",
    [SensorModel(delay_frames=0), SensorModel(delay_frames=0, joint_noise=0.01, orientation_noise=0.0)],
    ids=["default", "joint-noise-no-orientation"],
)
def test_one_draw_per_record_equals_field_by_field_draws(model):
    # 250 records: the noise drawn ahead runs out twice (sensor_model._AHEAD = 100); from record 130 on there are
    # two joints, so with encoder noise a record's draw gets longer in the middle of what was drawn ahead
    records = [
        dataclasses.replace(_record(0.01 * k), q=np.array([0.1 + 0.01 * k, -0.2][: 1 + (k >= 130)])) for k in range(250)
    ]
    fast = DelayedNoisySensors(model, seed=11)
    seen = [fast.push(r) for r in records]
    for a, b in zip(seen, _noisy_reference(model, 11, records), strict=True):
        for name in ("q", "imu_quat", "imu_gyro", "imu_acc", "fsr_left", "fsr_right"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_one_mj_step_equals_the_split_step_with_ctrl_between(tiny_model):
    # run_closed_loop sets ctrl and xfrc_applied before one mj_step between control ticks, and between
    # mj_step1 and mj_step2 on a tick: bit for bit the same physics
    a, b = mujoco.MjData(tiny_model), mujoco.MjData(tiny_model)
    for i in range(200):
        u = np.full(tiny_model.nu, 0.05 * np.sin(0.1 * i))
        mujoco.mj_step1(tiny_model, a)
        a.ctrl[:] = u
        a.xfrc_applied[1, 0] = 0.3 * np.cos(0.1 * i)
        mujoco.mj_step2(tiny_model, a)
        b.ctrl[:] = u
        b.xfrc_applied[1, 0] = 0.3 * np.cos(0.1 * i)
        mujoco.mj_step(tiny_model, b)
    assert np.array_equal(a.qpos, b.qpos) and np.array_equal(a.qvel, b.qvel)
    assert np.array_equal(a.sensordata, b.sensordata)


def test_divergence_monitor_reports_nan_and_passes_huge_finite_states(tiny_model):
    data = mujoco.MjData(tiny_model)
    mon = DivergenceMonitor(data)
    mujoco.mj_step(tiny_model, data)
    data.qvel[:2] = 1.5e308  # finite, but their sum overflows: the check must look entry by entry
    with np.errstate(over="ignore"):
        assert mon.check(data) is None
    data.time += 0.002
    data.qvel[:2] = 0.0
    data.qpos[2] = np.nan
    assert mon.check(data) == f"NaN or inf in the state at t = {data.time:.4f} s"


def test_recorder_blocks_equal_one_store_per_value_with_signals_appearing_and_vanishing():
    from walker.sim.closed_loop import _Recorder

    rng = np.random.default_rng(0)
    rows = []
    for i in range(30):
        row = {"t": 0.01 * i, "a": float(rng.normal()), "b": np.float64(rng.normal())}
        if 10 <= i < 20:
            row["late"] = float(rng.normal())  # appears at row 10, gone after row 19
        if i == 25:
            row = {"b": -0.0, "t": 0.25, "a": np.nan}  # same keys, another order
        rows.append(row)
    rec = _Recorder(40)
    plain: dict[str, np.ndarray] = {}
    for i, row in enumerate(rows):
        rec.add((), row)
        for k, v in row.items():
            plain.setdefault(k, np.full(40, np.nan))[i] = v
    cols = rec.finish()
    assert list(cols) == list(plain)
    for k, col in cols.items():
        expected = plain[k][: len(rows)]
        assert np.array_equal(col, expected, equal_nan=True) and np.array_equal(np.signbit(col), np.signbit(expected))


def test_recorder_head_and_info_rows_equal_the_merged_dicts():
    # add(head, info) records the row dict(zip(head_keys, head)) | info: signals appearing and vanishing, and an
    # info key that repeats a head key (its value in the head key's place)
    from walker.sim.closed_loop import _Recorder

    head_keys = ("t", "x")
    rng = np.random.default_rng(1)
    parts = []
    for i in range(30):
        info = {"a": float(rng.normal()), "b": np.float64(rng.normal())}
        if 5 <= i < 12:
            info["late"] = float(rng.normal())
        if 15 <= i < 18:
            info = {"x": -0.0, **info}  # repeats the head key "x"
        parts.append(((0.01 * i, float(rng.normal())), info))
    fast, plain = _Recorder(40, head_keys), _Recorder(40)
    for head, info in parts:
        fast.add(head, info)
        row = dict(zip(head_keys, head, strict=True))
        row.update(info)
        plain.add((), row)
    a, b = fast.finish(), plain.finish()
    assert list(a) == list(b) == ["t", "x", "a", "b", "late"]
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True) and np.array_equal(np.signbit(a[k]), np.signbit(b[k])), k
    assert np.array_equal(np.signbit(a["x"][15:18]), [True] * 3)  # the info's -0.0


def test_the_orientation_filter_reads_mujocos_gyro_in_the_imu_frame(tiny_model):
    """The estimator's complementary filter predicts with the gyro as a rate in the IMU frame; MuJoCo's ``gyro``
    and ``framequat`` sensors must agree with that: a body tumbling in the air at about 1 rad/s, read every 10 ms,
    is followed to within 0.2 mrad of the reported orientation, while the rate taken in the world frame lags by
    tens of milliradians."""
    from walker.estimation.orientation import OrientationFilter

    tiny_model.opt.gravity[:] = 0.0
    data = mujoco.MjData(tiny_model)
    data.qpos[2] = 1.0  # clear of the floor
    data.qvel[3:6] = [1.0, -0.6, 0.8]  # [rad/s] the free joint's angular velocity
    sensors = MujocoSensors(tiny_model)
    imu = mujoco.mj_name2id(tiny_model, mujoco.mjtObj.mjOBJ_SITE, "imu")
    filters = {"imu frame": OrientationFilter(0.1), "world frame": OrientationFilter(0.1)}
    worst = dict.fromkeys(filters, 0.0)
    for _ in range(100):
        mujoco.mj_forward(tiny_model, data)
        rec = sensors.read(data)
        rates = {"imu frame": rec.imu_gyro, "world frame": data.site_xmat[imu].reshape(3, 3) @ rec.imu_gyro}
        for name, f in filters.items():
            d = quat_mul(rec.imu_quat * [1, -1, -1, -1], f.update(rec.t, rec.imu_quat, rates[name]))
            worst[name] = max(worst[name], 2 * np.arctan2(np.linalg.norm(d[1:]), abs(d[0])))
        for _ in range(5):  # 10 ms at the tiny model's 2 ms step
            mujoco.mj_step(tiny_model, data)
    assert worst["imu frame"] < 2e-4  # 0.04 mrad here: the trapezoid on a rate that changes as the body tumbles
    assert worst["world frame"] > 1e-2
