"""The compiled foot-mass terms (WalkerConfig.kernels = "native", native/feet.hpp) equal the Python ones bit for bit."""

from __future__ import annotations

import copy
import math
import pickle
import types

import numpy as np
import pytest

import walker.control.walking_controller as wc
from walker.bench.walk_loop import run_walk
from walker.control import WalkerConfig, WalkingController, nao_like_setup
from walker.control.foot_masses import FeetPositions, feet_terms_kernel
from walker.control.walking_controller import Modification
from walker.errors import ConfigError
from walker.gait import Footstep, FootstepPlan, WalkCommand
from walker.kinematics import native

pytestmark = pytest.mark.skipif(not native.available(), reason="walker._native is not built")


@pytest.fixture(scope="module")
def setup():
    return nao_like_setup()


def _plans(setup) -> dict[str, FootstepPlan]:
    walk = WalkCommand(speed_x=0.10, step_duration=0.5)
    return {
        "walk": setup.plan_walk(walk, 6.0),
        "turn": setup.plan_walk(WalkCommand(speed_x=0.03, turn_rate=0.4, step_duration=0.6), 7.0),
        "sideways": setup.plan_walk(WalkCommand(speed_y=-0.04, step_duration=0.5, double_support=0.3), 6.0),
        # walk, stop on the spot, walk back sideways, stand
        "start_stop": setup.plan_walk(
            [(0.0, walk), (2.0, WalkCommand(step_duration=0.5)), (3.0, WalkCommand(speed_y=0.03))], 7.0
        ),
        "no_double_support": setup.plan_walk(WalkCommand(speed_x=0.05, step_duration=0.4, double_support=0.0), 4.0),
    }


def _bits(a) -> np.ndarray:
    """The float64 bit patterns of ``a`` (tells -0.0 from 0.0 and NaNs apart)."""
    return np.ascontiguousarray(np.asarray(a, dtype=float)).view(np.int64)


def _same(a, b) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(_bits(a), _bits(b))


def _kernel(plan, n=4, t0=0.0, mass=5.0, config=None):
    """A stand-alone kernel on arrays of its own (n frames)."""
    arrays = np.zeros((n, 2, 3)), np.zeros(n), np.zeros((n, 2))
    kernel = feet_terms_kernel(*arrays, t0, mass, WalkerConfig() if config is None else config)
    kernel.set_plan(plan)
    return kernel, arrays


def _times(plan) -> list[float]:
    ts = np.arange(plan.t_start - 0.3, plan.t_final + 0.3, 0.0025).tolist()
    for s in plan:
        for t in (s.t_begin, s.t_single, s.t_end):
            ts += [t, math.nextafter(t, -math.inf), math.nextafter(t, math.inf)]
    return [*ts, math.nan, math.inf, -math.inf, -0.0, 1e300, -1e300]


@pytest.mark.parametrize("name", ["walk", "turn", "sideways", "start_stop", "no_double_support"])
def test_native_sole_positions_equal_feet_positions_bit_for_bit(setup, name):
    plan = _plans(setup)[name]
    moved = plan.shifted(len(plan) // 2, 0.013, -0.021).shifted(len(plan) - 3, -0.01, 0.03)
    for p in (plan, moved, moved.landed_early(5, moved[4].t_single + 0.05)):
        for height in (0.02, 0.0, 0.037):
            kernel, _ = _kernel(p, config=WalkerConfig(step_height=height))
            ref = FeetPositions(p, height)
            for t in _times(p):
                assert _same(kernel.positions(t), ref.positions(t)), (name, t)
    assert max(kernel.positions(t)[1][2] for t in _times(p)[:-6]) > 0.03  # the swings are in it


def _controllers(setup, plan, **settings):
    return {k: WalkingController(setup, plan, WalkerConfig(kernels=k, **settings)) for k in ("python", "native")}


def _assert_terms_equal(ctrls):
    py, nat = ctrls["python"], ctrls["native"]
    assert nat._terms_kernel is not None and py._terms_kernel is None
    assert (py._valid, py._sampled) == (nat._valid, nat._sampled)
    assert _same(py.samples, nat.samples) and _same(py.D, nat.D) and _same(py.S, nat.S)


@pytest.mark.parametrize("name", ["walk", "turn", "sideways", "start_stop"])
@pytest.mark.parametrize("foot_mass", [1.2, 0.0])
def test_terms_tick_by_tick_with_plan_changes_equal_the_python_path_bit_for_bit(setup, name, foot_mass):
    plan = _plans(setup)[name]
    ctrls = _controllers(setup, plan, foot_mass=foot_mass)
    ctrl = ctrls["native"]
    n = len(ctrl.ref)
    # a lunge-like change every tick for a while, a later change of the footsteps from the swinging foot's on, and
    # a landing ahead of time (the plan-change paths: a window of ~N frames refilled each time)
    k1, k2, k3 = n // 5, n // 3, n // 2
    changes = {k: plan.shifted(4, 0.0005 * (k - k1 + 1), 0.0003 * (k - k1 + 1)) for k in range(k1, k1 + 20)}
    changes[k2] = changes[k1 + 19].shifted(len(plan) - 3, -0.02, 0.01)
    swing = next(i for i in range(2, len(plan)) if plan[i - 1].t_single > ctrl.time(k3))
    changes[k3] = changes[k2].landed_early(swing, plan[swing - 1].t_single + 0.02)
    for k in range(n + 3):
        for c in ctrls.values():
            c.k = k
            if k in changes:
                mod = Modification(frame=k, shift=np.zeros(2), plan=changes[k], requested=np.zeros(2))
                c.apply(mod)
            c._ensure_terms(k + c.N + 4)
            if k % 7 == 0:
                c._ensure_terms(k + c.N + 4)  # a second call in the tick (after the balance hook): nothing new
        _assert_terms_equal(ctrls)
    assert ctrl._valid == n
    if foot_mass:
        assert np.ptp(ctrl.D) > 0.0 and np.ptp(ctrl.S[:, 0]) > 0.0
    else:
        assert not ctrl.D.any() and not ctrl.S.any()


def test_whole_windows_at_once_equal_the_python_vectorised_branch_bit_for_bit(setup):
    plan = _plans(setup)["walk"]
    ctrls = _controllers(setup, plan)
    for c in ctrls.values():
        c._ensure_terms(len(c.ref))  # the rest of the run in one go
    _assert_terms_equal(ctrls)
    for frame, upto in ((150, 400), (151, 153), (0, 9), (1, 3), (2, 7), (len(plan) * 20, 10**6)):
        moved = plan.shifted(3, 0.01 * (frame % 7), -0.003)
        for c in ctrls.values():
            c._foot_terms(moved, frame)
            c._ensure_terms(upto)
        _assert_terms_equal(ctrls)


def _python_fill(ns, upto):
    """WalkingController._ensure_terms' Python path on a stand-in holding only what it reads."""
    WalkingController._ensure_terms(ns, upto)


def _stand_ins(plan, n, t0, dt, mass, foot_mass, mass_height, gravity, height):
    """The Python path's stand-in and a kernel on arrays of their own, with settings no WalkerConfig allows."""
    config = types.SimpleNamespace(
        control_dt=dt, step_height=height, foot_mass=foot_mass, foot_mass_height=mass_height, gravity=gravity
    )
    ns = types.SimpleNamespace(
        ref=np.zeros((n, 2)), samples=np.zeros((n, 2, 3)), D=np.zeros(n), S=np.zeros((n, 2)), _valid=0, _sampled=0,
        _sampler=FeetPositions(plan, height), _terms_kernel=None, t0=t0, dt=dt, m_foot=foot_mass, mass=mass,
        config=config,
    )  # fmt: skip
    arrays = np.zeros((n, 2, 3)), np.zeros(n), np.zeros((n, 2))
    kernel = feet_terms_kernel(*arrays, t0, mass, config)  # type: ignore[arg-type]
    kernel.set_plan(plan)
    return ns, kernel, arrays


@pytest.mark.parametrize(
    "t0, dt, mass, foot_mass, mass_height, gravity, height",
    [
        (-1.0, 0.01, 5.0, 1.2, 0.03, 9.81, 0.02),  # frames before the plan starts and after it ends
        (math.nan, 0.01, 5.0, 1.2, 0.03, 9.81, 0.02),
        (0.0, math.nan, 5.0, 1.2, 0.03, 9.81, 0.02),
        (0.0, 0.0, 5.0, 1.2, 0.03, 9.81, 0.02),
        (0.3, -0.01, 5.0, 1.2, 0.03, 9.81, 0.02),
        (0.0, 0.01, math.inf, math.nan, -0.03, -9.81, math.nan),
        (0.0, 0.02, -0.0, -0.0, -0.0, -0.0, -0.0),
        (1e-300, 1e-310, 5.0, 1e300, 1e300, 1e300, 1e-300),
    ],
)
def test_odd_settings_give_the_python_numbers(setup, t0, dt, mass, foot_mass, mass_height, gravity, height):
    plan = _plans(setup)["walk"]
    n = 700
    ns, kernel, (samples, D, S) = _stand_ins(plan, n, t0, dt, mass, foot_mass, mass_height, gravity, height)
    valid = sampled = 0
    raised = set()
    for upto in (1, 2, 3, 50, 51, 52, 300, 310, n, n + 5):
        errors = []
        with np.errstate(all="ignore"):  # the vectorised branch's inf and nan, as the kernel's
            try:
                _python_fill(ns, upto)
            except ArithmeticError as exc:
                errors.append(type(exc))
        try:
            valid, sampled = kernel.fill(upto, valid, sampled)
        except ArithmeticError as exc:
            errors.append(type(exc))
            sampled = ns._sampled  # the Python path counted its samples before the error (the kernel takes them again)
        assert errors in ([], [ZeroDivisionError] * 2), (upto, errors)
        raised.update(errors)
        assert (valid, sampled) == (ns._valid, ns._sampled)
        assert _same(samples, ns.samples) and _same(D, ns.D) and _same(S, ns.S), upto
    # Python floats divide by dt * dt = 0 in the one-by-one branch only (numpy's gives inf and nan, as C)
    assert raised == ({ZeroDivisionError} if dt * dt == 0.0 else set())


def test_a_plan_the_python_path_refuses_raises_the_same_error_at_the_same_frame(setup):
    plan = _plans(setup)["walk"]
    steps = list(plan)
    i = 6  # footstep 7 on the side of footstep 6: no swing during the single support of 6
    steps[i + 1] = Footstep(steps[i].side, *(getattr(steps[i + 1], a) for a in ("x", "y", "yaw", "t_begin", "t_end")))
    bad = FootstepPlan(tuple(steps))
    ctrls = _controllers(setup, plan)
    errors = {}
    for kernels, c in ctrls.items():
        c._foot_terms(bad, 0)
        with pytest.raises(ConfigError, match="do not alternate sides") as info:
            c._ensure_terms(len(c.ref))
        errors[kernels] = str(info.value)
    assert errors["python"] == errors["native"]
    _assert_terms_equal(ctrls)  # the same samples taken up to the refused one, the counts as before
    frame = ctrls["native"]._frame(bad[i].t_single)
    assert ctrls["native"].samples[frame - 1].any() and not ctrls["native"].samples[frame + 1].any()
    # one side only: phase_at's error
    lefts = FootstepPlan((Footstep("left", 0.0, 0.05, 0.0, 0.0, 1.0), Footstep("left", 0.1, 0.05, 0.0, 1.0, 2.0)))
    kernel, _ = _kernel(lefts)
    with pytest.raises(ConfigError, match="no right footstep"):
        kernel.positions(0.5)
    with pytest.raises(ConfigError, match="no right footstep"):
        kernel.fill(4, 0, 0)


def test_the_kernel_refuses_what_it_cannot_write_into_or_read(setup):
    mod = native.load()
    plan = _plans(setup)["walk"]
    good = np.zeros((5, 2, 3)), np.zeros(5), np.zeros((5, 2))
    consts = (0.0, 0.01, 0.02, 5.0, 1.2, 0.03, 9.81)
    cases = [
        ((good[0].astype(np.float32), good[1], good[2]), "samples must be a float64 array"),
        ((np.zeros((5, 2, 6))[:, :, ::2], good[1], good[2]), "samples must be C-contiguous"),
        ((good[0], np.zeros(4), good[2]), r"D must have shape \(5,\), got \(4,\)"),
        ((good[0], good[1], np.zeros((5, 3))), r"S must have shape \(5, 2\), got \(5, 3\)"),
        ((np.zeros((5, 3, 3)), good[1], good[2]), r"samples must have shape \(n, 2, 3\), got \(5, 3, 3\)"),
    ]
    frozen = np.zeros(5)
    frozen.flags.writeable = False
    cases.append(((good[0], frozen, good[2]), "D must be writeable"))
    for arrays, message in cases:
        with pytest.raises(ValueError, match=message):
            mod.FeetTerms(*arrays, *consts, on_error=None)
    kernel = mod.FeetTerms(*good, *consts, on_error=lambda *args: None)
    with pytest.raises(ValueError, match="no plan"):
        kernel.fill(3, 0, 0)
    step = types.SimpleNamespace(side="up", x=0.0, y=0.0, t_begin=0.0, double_support=0.0, t_end=1.0)
    with pytest.raises(ValueError, match="footstep 0: side must be 'left' or 'right', got 'up'"):
        kernel.set_plan(types.SimpleNamespace(steps=(step,)))
    kernel.set_plan(plan)
    with pytest.raises(ValueError, match=r"valid = 6, sampled = 0; valid range is \[0, 5\]"):
        kernel.fill(3, 6, 0)
    # an error callback that raises nothing where the Python path should have
    kernel.set_plan(
        FootstepPlan((Footstep("left", 0.0, 0.05, 0.0, 0.0, 1.0), Footstep("left", 0.1, 0.05, 0.0, 1.0, 2.0)))
    )
    with pytest.raises(RuntimeError, match="the Python path raised nothing"):
        kernel.positions(0.5)


def test_a_missing_or_stale_module_is_refused_clearly(monkeypatch, stale_native_module):
    plan_arrays = np.zeros((3, 2, 3)), np.zeros(3), np.zeros((3, 2))

    def missing(name):
        raise ImportError(name)

    monkeypatch.setattr(native.importlib, "import_module", missing)
    with pytest.raises(ConfigError, match=r"not built: run `make native`"):
        feet_terms_kernel(*plan_arrays, 0.0, 5.0, WalkerConfig())
    stale_native_module("feet.hpp")
    with pytest.raises(ConfigError, match=r"older than their sources \(feet.hpp\).*make native"):
        feet_terms_kernel(*plan_arrays, 0.0, 5.0, WalkerConfig())


def test_a_copied_controller_fills_its_own_arrays(setup):
    plan = _plans(setup)["walk"]
    ctrls = _controllers(setup, plan)
    moved = plan.shifted(5, 0.01, 0.0)
    for c in ctrls.values():
        c._ensure_terms(300)
        c._foot_terms(moved, 200)
    nat = ctrls["native"]
    before = nat.samples.copy(), nat.D.copy(), nat.S.copy()
    for twin in (copy.deepcopy(nat), pickle.loads(pickle.dumps(nat))):
        assert twin._terms_kernel is not nat._terms_kernel
        twin._ensure_terms(len(twin.ref))
        assert _same(nat.samples, before[0]) and _same(nat.D, before[1]) and _same(nat.S, before[2])
        ctrls["native"] = twin
        py = copy.deepcopy(ctrls["python"])
        py._ensure_terms(len(py.ref))
        _assert_terms_equal({"python": py, "native": twin})


def test_a_walk_logs_the_same_bit_for_bit_with_the_python_foot_terms(monkeypatch):
    # every other part on the native kernels: the foot terms' kernel alone differs between the two runs
    command = WalkCommand(speed_x=0.10, step_duration=0.5)
    native_run = run_walk(command, 3.0, probe=False)
    monkeypatch.setattr(wc, "feet_terms_kernel", lambda *args: None)
    python_run = run_walk(command, 3.0, probe=False)
    assert native_run[1]._terms_kernel is not None and python_run[1]._terms_kernel is None
    a, b = native_run[0].columns, python_run[0].columns
    assert native_run[0].status == python_run[0].status == "ok"
    assert a.keys() == b.keys()
    for column in a:
        assert _same(a[column], b[column]), column
