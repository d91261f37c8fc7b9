"""The compiled estimator tick (EstimatorConfig.backend = "native", native/estimator.hpp) against the Python
reference: every field of every Estimate over the sensor records of a closed-loop MuJoCo walk and over scripted
records (support switches, double support, a foot in the air, no load, noise, a repeated record, a NaN reading),
with each way of giving the support sole, with and without the orientation filter, with FSR load points, FSR
frames and points on other bodies; its parts (orientation filter, floating base) on their own; copies; and the
errors for bad records."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import numpy as np
import pinocchio as pin
import pytest

from walker.control import WalkerConfig, WalkingController, nao_like_setup
from walker.errors import ConfigError, SimulationError
from walker.estimation import Estimate, EstimatorConfig, FloatingBaseEstimator, StateEstimator
from walker.estimation.orientation import OrientationFilter
from walker.gait import WalkCommand
from walker.interfaces import SensorRecord
from walker.kinematics import native

# [m], [rad], [m/s]: the largest difference allowed between the backends (they differ by rounding only: numpy's
# BLAS sums with fused multiply-adds, the kernels as written; about 1e-16 on positions, 1e-14 on velocities)
TOL = 1e-12
WEIGHT = 50.0  # [N] about the nao_like robot's weight


@pytest.fixture(scope="module")
def setup():
    return nao_like_setup()


@pytest.fixture(scope="module")
def walk():
    """(record, plan soles by side) of each control tick of a 3 s closed-loop walk in MuJoCo (noisy, delayed
    sensors; standing, three steps, stopping): what WalkingController hands its estimator."""
    from walker.bench.walk_loop import run_walk

    captured: list[tuple[SensorRecord, dict[str, np.ndarray] | None]] = []
    original = StateEstimator.update

    def spy(self, record, p_world_support=None, p_world_soles=None):
        soles = None if p_world_soles is None else {side: p_world_soles[side] for side in ("left", "right")}
        captured.append((record, soles))
        return original(self, record, p_world_support=p_world_support, p_world_soles=p_world_soles)

    mp = pytest.MonkeyPatch()
    mp.setattr(StateEstimator, "update", spy)
    try:
        run_walk(WalkCommand(speed_x=0.1, step_duration=0.4), 3.0, probe=False)
    finally:
        mp.undo()
    return captured


def scripted(walk) -> list[SensorRecord]:
    """The walk's noisy encoder and IMU readings under scripted FSR loads: no load, the left foot alone (the right
    in the air), a double support moving the load onto the right foot (a switch) with noise that reads below zero,
    the right foot alone, no load again (the support is held), back onto the left foot; a record repeated (a delay
    line filling up) and one NaN reading."""
    records = [r for r, _ in walk[100:]]
    shares = [None] * 3 + [1.0] * 3 + list(np.linspace(0.9, 0.1, 9)) + [0.0] * 4 + [None] * 2
    shares += list(np.linspace(0.1, 0.9, 9)) + [1.0] * 3
    rng = np.random.default_rng(3)
    out = []
    for k, share in enumerate(shares):
        fl, fr = np.zeros(4), np.zeros(4)
        if share is not None:
            fl = np.full(4, WEIGHT * share / 4) + rng.normal(scale=0.3, size=4)
            fr = np.full(4, WEIGHT * (1.0 - share) / 4) + rng.normal(scale=0.3, size=4)
        out.append(dataclasses.replace(records[k], fsr_left=fl, fsr_right=fr))
    out.insert(10, out[9])
    nan = out[12].fsr_left.copy()
    nan[2] = np.nan
    out[12] = dataclasses.replace(out[12], fsr_left=nan)
    return out


def frames_of(setup, kind: str):
    """The robot's sensor frames: its FSR load points ("load points"), its FSR frames themselves ("fsr frames"),
    or FSR frames mixed with points of other bodies, load points on the left foot only ("mixed")."""
    fr = setup.frames
    if kind == "load points":
        return fr
    if kind == "fsr frames":
        return dataclasses.replace(fr, left_fsr_points=None, right_fsr_points=None)
    return dataclasses.replace(
        fr,
        left_fsr=("LFsrFL", "l_tibia", "LFsrRL", "l_ankle_pitch"),
        right_fsr=("r_thigh", "RFsrFR", "head", "RFsrRR"),
        right_fsr_points=None,
    )


def estimator(setup, backend: str, tau: float = 0.1, kind: str = "load points", **kw) -> StateEstimator:
    soles = setup.sole_positions()
    config = EstimatorConfig(frames_of(setup, kind), orientation_time_constant=tau, backend=backend, **kw)
    return StateEstimator(setup.kinematics, config, soles["left"], soles["right"])


def run(est: StateEstimator, ticks, mode: str, supports: list[str] | None = None) -> list[Estimate]:
    """Estimates of (record, plan soles) ticks; the support sole: its anchor ("anchor"), the plan's by side
    ("soles"), or given outright ("support": the plan's sole of ``supports[k]``, the support foot at tick k)."""
    out = []
    for k, (record, soles) in enumerate(ticks):
        if mode == "anchor" or soles is None:
            out.append(est.update(record))
        elif mode == "soles":
            out.append(est.update(record, p_world_soles=soles))
        else:
            assert supports is not None
            out.append(est.update(record, p_world_support=soles[supports[k]]))
    return out


def close(a, b, what: str) -> None:
    """``a`` and ``b`` both None, or arrays of one shape within TOL (NaN where the other is NaN)."""
    assert (a is None) == (b is None), what
    if a is None:
        return
    assert type(a) is type(b) is np.ndarray and a.shape == b.shape and a.dtype == b.dtype, what
    assert np.array_equal(np.isnan(a), np.isnan(b)), what
    ok = ~np.isnan(a)
    assert np.all(np.abs(a[ok] - b[ok]) <= TOL), f"{what}: {np.max(np.abs(a[ok] - b[ok]))}"


def same_float(a: float, b: float, what: str) -> None:
    assert type(a) is type(b) is float, what
    assert a == b or (np.isnan(a) and np.isnan(b)), f"{what}: {a} != {b}"


def assert_same(ref: list[Estimate], nat: list[Estimate]) -> None:
    assert len(ref) == len(nat)
    for k, (a, b) in enumerate(zip(ref, nat, strict=True)):
        w = f"tick {k}"
        assert type(b) is Estimate and a.t == b.t, w
        assert (a.support, a.support_changed) == (b.support, b.support_changed), w
        for name in ("R_world_base", "p_world_base", "com", "joints", "q"):
            close(getattr(a.base, name), getattr(b.base, name), f"{w} base.{name}")
        assert np.array_equal(a.base.joints, b.base.joints), w  # a reordering: exact
        for name in ("com", "com_velocity", "com_odometry"):
            close(getattr(a, name), getattr(b, name), f"{w} {name}")
        assert b.com is b.base.com, w
        assert a.soles.keys() == b.soles.keys(), w
        for side in a.soles:
            close(a.soles[side], b.soles[side], f"{w} soles[{side}]")
        close(a.zmp.zmp, b.zmp.zmp, f"{w} zmp")
        for side in ("left", "right"):
            pa, pb = getattr(a.zmp, side), getattr(b.zmp, side)
            same_float(pa.force, pb.force, f"{w} zmp.{side}.force")  # the same sums in the same order
            close(pa.cop, pb.cop, f"{w} zmp.{side}.cop")


def assert_same_state(a: StateEstimator, b: StateEstimator) -> None:
    for side in ("left", "right"):
        close(a.anchors[side], b.anchors[side], f"anchors[{side}]")
        close(a.odometry[side], b.odometry[side], f"odometry[{side}]")


@pytest.mark.parametrize("tau", [0.1, 0.0])
@pytest.mark.parametrize("mode", ["soles", "anchor", "support"])
def test_native_estimates_equal_the_python_ones_over_a_closed_loop_walk(setup, walk, mode, tau):
    # the support foot of each tick (from the loads alone): where "support" gives the sole outright
    supports = [e.support for e in run(estimator(setup, "python", tau), walk, "anchor")]
    ref_est, nat_est = estimator(setup, "python", tau), estimator(setup, "native", tau)
    ref, nat = run(ref_est, walk, mode, supports), run(nat_est, walk, mode, supports)
    assert_same(ref, nat)
    assert_same_state(ref_est, nat_est)
    # the walk has what the comparison must cover: support switches, double support, single support, no ZMP
    assert sum(e.support_changed for e in ref) >= 3
    assert any(e.zmp.left.in_contact and e.zmp.right.in_contact for e in ref)
    assert any(e.zmp.left.in_contact != e.zmp.right.in_contact for e in ref)
    assert any(e.zmp.zmp is None for e in ref)


def test_native_estimates_equal_the_python_ones_when_the_given_support_sole_jumps(setup, walk):
    # a plan shifted under the stance foot (an early landing followed): the CoM jumps with it and the velocity
    # filter holds over the jump instead of differentiating it
    supports = [e.support for e in run(estimator(setup, "python"), walk, "anchor")]
    shifted = [
        (record, {side: p + np.array([0.002 * (k // 40), 0.0, 0.0]) for side, p in soles.items()})
        for k, (record, soles) in enumerate(walk)
    ]
    ref = run(estimator(setup, "python"), shifted, "support", supports)
    assert_same(ref, run(estimator(setup, "native"), shifted, "support", supports))
    held = [k for k in range(40, len(walk), 40) if not ref[k].support_changed]
    assert held and all(np.array_equal(ref[k].com_velocity, ref[k - 1].com_velocity) for k in held)


@pytest.mark.parametrize("kind", ["fsr frames", "mixed"])
def test_native_estimates_equal_the_python_ones_with_fsr_frames_and_points_on_other_bodies(setup, walk, kind):
    ref_est = estimator(setup, "python", kind=kind)
    nat_est = estimator(setup, "native", kind=kind)
    assert_same(run(ref_est, walk, "soles"), run(nat_est, walk, "soles"))
    assert_same_state(ref_est, nat_est)


@pytest.mark.parametrize("tau", [0.1, 0.0])
def test_native_estimates_equal_the_python_ones_under_scripted_loads(setup, walk, tau):
    records = scripted(walk)
    ticks = [(r, None) for r in records]
    for kw in ({}, {"odometry_min_share": 0.4, "support_hysteresis": 0.3, "ground_height": 0.01}):
        ref_est, nat_est = estimator(setup, "python", tau, **kw), estimator(setup, "native", tau, **kw)
        ref, nat = run(ref_est, ticks, "anchor"), run(nat_est, ticks, "anchor")
        assert_same(ref, nat)
        assert_same_state(ref_est, nat_est)
        supports = [e.support for e in ref]
        assert "left" in supports and "right" in supports and sum(e.support_changed for e in ref) == 2
        assert ref[0].zmp.zmp is None and ref[20].zmp.zmp is None  # no load: no ZMP, the support held
        assert np.isnan(ref[12].zmp.left.force) and ref[12].zmp.zmp is None


def test_native_orientation_filter_equals_the_python_one_bit_for_bit():
    # first records, restarts (a record earlier than the last), repeated times, unnormalised and sign-flipped
    # quaternions: the same operations on the same floats
    rng = np.random.default_rng(0)
    mod = native.load()
    for tau in (0.0, 0.05, 0.3):
        ref, nat = OrientationFilter(tau), mod.OrientationFilter(tau)
        t = 0.0
        for k in range(400):
            t += 0.01 if k < 5 else float(rng.choice([0.01, 0.0, 0.013, -0.05]))
            q = rng.normal(size=4) * rng.uniform(0.5, 2.0)
            g = rng.normal(size=3)
            a, b = ref.update(t, q, g), nat.update(t, q, g)
            assert np.array_equal(a, b), (tau, k)


def test_native_floating_base_equals_the_python_one(setup):
    # rigid sole points (after set_sole_points on rows that are not contiguous) and points of other bodies
    kin, fr = setup.kinematics, setup.frames
    names = ("LFsrFL", "imu", "RFsrRR", "l_tibia", "LFsrRR", "head", "RFsrFL")
    fb = FloatingBaseEstimator(kin, fr.imu, fr.left_sole, fr.right_sole, points=names)
    fb.set_sole_points("left", np.array([0, 4]), np.array([[0.1, 0.05, 0.0], [-0.05, 0.04, -0.01]]))
    fb.set_sole_points("right", np.array([6, 3]), np.array([[0.09, -0.05, 0.0], [0.0, 0.0, 0.02]]))
    kernel = fb.native_kernel()
    rng = np.random.default_rng(5)
    for i in range(20):
        q = pin.integrate(kin.model, setup.q_stand, rng.normal(scale=0.2, size=kin.model.nv))
        quat = rng.normal(size=4)
        support = ("left", "right")[i % 2]
        p_sole = rng.normal(scale=0.2, size=3)
        base, soles, pts = fb.update(q[7:], quat, support, p_sole)
        R, p, com, sole_l, sole_r, pts_n = kernel.update(q[7:], quat, support, p_sole)
        for a, b in ((base.R_world_base, R), (base.p_world_base, p), (base.com, com), (soles["left"], sole_l)):
            close(a, b, f"config {i}")
        close(soles["right"], sole_r, f"config {i}")
        close(pts, pts_n, f"config {i}")


def test_a_copy_of_a_native_estimator_continues_exactly_as_the_original(setup, walk):
    half = len(walk) // 2
    est = estimator(setup, "native")
    run(est, walk[:half], "soles")
    assert est.anchors["left"].shape == (3,)  # a snapshot of the kernel's state on the way
    copies = [copy.deepcopy(est), pickle.loads(pickle.dumps(est))]
    rest = run(est, walk[half:], "soles")
    for clone in copies:
        assert clone.config.backend == "native" and clone._kernel is not None
        again = run(clone, walk[half:], "soles")
        for a, b in zip(rest, again, strict=True):
            assert (a.support, a.support_changed) == (b.support, b.support_changed)
            assert np.array_equal(a.com, b.com) and np.array_equal(a.com_velocity, b.com_velocity)
            assert np.array_equal(a.base.R_world_base, b.base.R_world_base)
            assert np.array_equal(a.com_odometry, b.com_odometry)
    # the state carried across matters: a fresh estimator on the same records does not continue the same way
    fresh = run(estimator(setup, "native"), walk[half:], "soles")
    assert not np.array_equal(fresh[0].base.R_world_base, rest[0].base.R_world_base)  # the orientation filter
    assert not np.array_equal(fresh[0].com_velocity, rest[0].com_velocity)  # the velocity filter
    # and the Python backend's copies still work
    ref = estimator(setup, "python")
    run(ref, walk[:half], "soles")
    assert copy.deepcopy(ref)._kernel is None


def test_set_anchor_and_the_snapshots_reach_the_kernel(setup, walk):
    ref, nat = estimator(setup, "python"), estimator(setup, "native")
    ticks = walk[:60]
    run(ref, ticks, "anchor"), run(nat, ticks, "anchor")
    for est in (ref, nat):
        est.set_anchor("left", np.array([0.01, 0.1, 0.0]))
        est.set_anchor("right", [0.02, -0.1, 0.0])
    assert_same(run(ref, walk[60:120], "anchor"), run(nat, walk[60:120], "anchor"))
    assert_same_state(ref, nat)


def test_the_walking_controller_passes_its_kernels_to_the_estimator(setup):
    plan = setup.plan_walk(WalkCommand(speed_x=0.1, step_duration=0.4), 3.0, 0.5)
    for kernels in ("python", "native"):
        ctrl = WalkingController(setup, plan, WalkerConfig(kernels=kernels))
        assert ctrl.estimator.config.backend == kernels
        assert (ctrl.estimator._kernel is None) == (kernels == "python")


def test_an_unknown_backend_names_the_field_and_the_choices(setup):
    with pytest.raises(ConfigError, match=r"EstimatorConfig.backend = 'fast' is not a valid choice; valid choices: "):
        EstimatorConfig(setup.frames, backend="fast")
    with pytest.raises(ConfigError, match=r"valid choices: 'python', 'native'"):
        EstimatorConfig(setup.frames, backend="fast")


def _nan_at(v: np.ndarray, i: int) -> np.ndarray:
    v = np.array(v, dtype=float)
    v[i] = np.nan
    return v


BAD_RECORDS = {
    # name: (orientation time constant, record changes, update keywords)
    "NaN orientation, filtered": (0.1, {"imu_quat": lambda r: _nan_at(r.imu_quat, 1)}, {}),
    "NaN orientation, unfiltered": (0.0, {"imu_quat": lambda r: _nan_at(r.imu_quat, 1)}, {}),
    "zero orientation": (0.1, {"imu_quat": lambda r: np.zeros(4)}, {}),
    "zero orientation, unfiltered": (0.0, {"imu_quat": lambda r: np.zeros(4)}, {}),
    "NaN rate": (0.1, {"imu_gyro": lambda r: _nan_at(r.imu_gyro, 2)}, {}),
    "short orientation, filtered": (0.1, {"imu_quat": lambda r: r.imu_quat[:3]}, {}),
    "short orientation, unfiltered": (0.0, {"imu_quat": lambda r: r.imu_quat[:3]}, {}),
    "long rate": (0.1, {"imu_gyro": lambda r: np.zeros(4)}, {}),
    "short joint vector": (0.1, {"q": lambda r: r.q[:-1]}, {}),
    "missing joints": (0.1, {"q": lambda r: r.q[:-1], "joint_names": lambda r: r.joint_names[:-1]}, {}),
    "five left FSRs": (0.1, {"fsr_left": lambda r: np.ones(5)}, {}),
    "three right FSRs": (0.1, {"fsr_right": lambda r: np.ones(3)}, {}),
    "time going back": (0.1, {"t": lambda r: r.t - 0.5}, {}),
    "NaN time": (0.1, {"t": lambda r: np.nan}, {}),
    "NaN time, unfiltered": (0.0, {"t": lambda r: np.nan}, {}),
    "orientation of shape (4, 1), unfiltered": (0.0, {"imu_quat": lambda r: r.imu_quat[:, None]}, {}),
    "FSRs of shape (4, 1)": (0.1, {"fsr_right": lambda r: r.fsr_right[:, None]}, {}),
    "NaN support sole": (0.1, {}, {"p_world_support": np.array([np.nan, 0.0, 0.0])}),
    "support sole of shape (1, 3)": (0.1, {}, {"p_world_support": np.zeros((1, 3))}),
    "NaN plan sole": (0.1, {}, {"p_world_soles": {"left": np.full(3, np.nan), "right": np.full(3, np.nan)}}),
}


@pytest.mark.parametrize("name", list(BAD_RECORDS))
def test_a_bad_record_gets_the_python_error_and_leaves_the_native_state_as_it_was(setup, walk, name):
    tau, changes, kw = BAD_RECORDS[name]
    ticks = walk[:40]
    good = walk[40][0]
    bad = dataclasses.replace(good, **{field: make(good) for field, make in changes.items()})
    errors = []
    for backend in ("python", "native"):
        est = estimator(setup, backend, tau)
        run(est, ticks, "anchor")
        with pytest.raises((ConfigError, SimulationError, TypeError)) as info:
            est.update(bad, **kw)
        errors.append((type(info.value), str(info.value)))
    assert errors[0] == errors[1]
    # the native tick is all or nothing: after the refused record it goes on as if it had never come
    est, twin = estimator(setup, "native", tau), estimator(setup, "native", tau)
    run(est, ticks, "anchor"), run(twin, ticks, "anchor")
    with pytest.raises((ConfigError, SimulationError, TypeError)):
        est.update(bad, **kw)
    after = [(good, None), *walk[41:50]]
    for a, b in zip(run(est, after, "anchor"), run(twin, after, "anchor"), strict=True):
        assert a.support == b.support and np.array_equal(a.com, b.com)
        assert np.array_equal(a.com_velocity, b.com_velocity)
        assert np.array_equal(a.base.R_world_base, b.base.R_world_base)


def test_bad_record_errors_name_the_field(setup, walk):
    est = estimator(setup, "native")
    record = walk[0][0]
    with pytest.raises(SimulationError, match=r"the orientation \[.*nan.*\] and the rate .* must be finite"):
        est.update(dataclasses.replace(record, imu_quat=_nan_at(record.imu_quat, 0)))
    with pytest.raises(ConfigError, match=r"the orientation must be 4 numbers .*; got shapes \(3,\) and \(3,\)"):
        est.update(dataclasses.replace(record, imu_quat=record.imu_quat[:3]))
    with pytest.raises(ConfigError, match=r"joint vector has shape \(23,\); the record names 24 joints"):
        est.update(dataclasses.replace(record, q=record.q[:-1]))
    with pytest.raises(ConfigError, match=r"got 5 FSR readings for 4 FSR positions"):
        est.update(dataclasses.replace(record, fsr_left=np.ones(5)))
    with pytest.raises(ConfigError, match=r"left sole position must be finite everywhere"):
        est.update(record, p_world_support=np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ConfigError, match=r"got 4 FSR readings for 4 FSR positions"):  # shape (4, 1)
        est.update(dataclasses.replace(record, fsr_left=np.ones((4, 1))))
