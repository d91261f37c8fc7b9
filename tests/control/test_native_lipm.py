"""The compiled LIPM tick (native/lipm.hpp): the delayed observer and the preview law over the body's window
equal their numpy references to rounding, keep their state where the Python objects have it, and refuse bad
arrays with the field's name."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from walker.control.delayed_observer import DelayedObserver
from walker.errors import ConfigError
from walker.kinematics import native
from walker.lipm import LipmParams, ObserverWeights, PreviewWeights, observer_gain, preview_gains
from walker.lipm.preview import PreviewController

LIPM = LipmParams(dt=0.01, com_height=0.26)
GAINS = preview_gains(LIPM, PreviewWeights(horizon=100, Qe=1.0, Qx=0.0, R=1e-6))
A0 = GAINS.model.A0
L = observer_gain(LIPM, ObserverWeights(Ql=np.diag((1.0, 1.0, 1.0)), Ro=np.diag((1.0, 1.0))))


def _run(obs: DelayedObserver, rng: np.random.Generator, ticks: int, now: bool) -> list[tuple[np.ndarray, ...]]:
    out = []
    for _ in range(ticks):
        delta = rng.normal(scale=0.01, size=(2, obs.x_hat.shape[1]))
        e, e_now, dT = obs.correct(delta, now=now)
        u = -GAINS.Gx @ obs.x_hat + rng.normal(scale=0.5, size=obs.x_hat.shape[1])  # stabilised: states stay small
        x_next = obs.advance(u)
        out.append((e, e_now, np.array(dT), x_next, obs.x_obs))
    return out


@pytest.mark.parametrize(("delay", "planes"), [(1, 2), (3, 2), (4, 1), (7, 3)])
def test_the_native_observer_tracks_the_python_one_to_rounding(delay, planes):
    x0 = np.random.default_rng(delay).normal(scale=0.02, size=(3, planes))
    ref, nat = (DelayedObserver(A0, LIPM.dt, L, delay, x0, backend=b) for b in ("python", "native"))
    assert nat._kernel is not None and ref._kernel is None
    for now in (True, False):
        a = _run(ref, np.random.default_rng(1), 300, now)
        b = _run(nat, np.random.default_rng(1), 300, now)
        for row_a, row_b in zip(a, b, strict=True):
            for x, y in zip(row_a, row_b, strict=True):
                if x is None or y is None:
                    assert x is None and y is None and not now
                    continue
                np.testing.assert_allclose(y, x, rtol=1e-11, atol=1e-13)
    # the inputs sent, oldest first, are the same record in both (the inputs feed back the state)
    assert len(nat.inputs) == len(ref.inputs) == delay
    for x, y in zip(ref.inputs, nat.inputs, strict=True):
        np.testing.assert_allclose(y, x, rtol=1e-11, atol=1e-13)
    # two implementations, not one run twice (numpy's products of two or more planes go to BLAS)
    if planes > 1:
        assert any(not np.array_equal(x[3], y[3]) for x, y in zip(a, b, strict=True))


def test_without_delay_the_native_backend_runs_the_python_code():
    x0 = np.array([[0.01, -0.02], [0.1, 0.0], [0.0, 0.03]])
    ref, nat = (DelayedObserver(A0, LIPM.dt, L, 0, x0, backend=b) for b in ("python", "native"))
    assert nat._kernel is None
    a, b = (_run(obs, np.random.default_rng(2), 50, True) for obs in (ref, nat))
    for x, y in zip(a, b, strict=True):
        for p, q in zip(x, y, strict=True):
            np.testing.assert_array_equal(p, q)


def test_a_copied_native_observer_goes_on_like_the_original():
    obs = DelayedObserver(A0, LIPM.dt, L, 3, np.zeros((3, 2)), backend="native")
    _run(obs, np.random.default_rng(3), 20, True)
    twins = (copy.deepcopy(obs), pickle.loads(pickle.dumps(obs)))
    expected = _run(obs, np.random.default_rng(4), 20, True)
    for twin in twins:
        assert twin._kernel is not None
        for x, y in zip(expected, _run(twin, np.random.default_rng(4), 20, True), strict=True):
            for p, q in zip(x, y, strict=True):
                np.testing.assert_array_equal(p, q)


def test_an_unknown_observer_backend_is_refused():
    with pytest.raises(ConfigError, match="observer backend = 'fast'.*'python', 'native'"):
        DelayedObserver(A0, LIPM.dt, L, 3, np.zeros((3, 2)), backend="fast")


def _body_window(ref, D, S, k, N, scale):
    """WalkingController.window: rows k .. k + N + 1 (k clamped), the body's reference with scale > 0."""
    k = min(k, len(ref) - N - 2)
    if not scale:
        return ref[k : k + N + 2]
    sl = slice(k, k + N + 2)
    return (D[sl, None] * ref[sl] - S[sl]) / scale


@pytest.mark.parametrize("scale", [0.0, 40.0])
def test_the_native_preview_law_equals_the_numpy_one_to_rounding(scale):
    rng = np.random.default_rng(5)
    n, N = 400, GAINS.horizon
    ref = rng.normal(scale=0.05, size=(n, 2))
    D = 50.0 + rng.normal(size=n)
    S = rng.normal(size=(n, 2))
    py = PreviewController(GAINS)
    kernel = native.load().LipmPreview(GAINS.GI, GAINS.Gx, GAINS.Gd)
    for k in (0, 1, 57, n - N - 2, n - N - 1, n - 1, n + 30):  # the last ones clamp to the last whole window
        x = rng.normal(scale=0.05, size=(3, 2))
        integral = rng.normal(scale=0.1, size=2)
        u_ref, i_ref = py.step(x, integral, _body_window(ref, D, S, k, N, scale))
        u, i_next = kernel.step(x, integral, ref, D, S, k, scale)
        np.testing.assert_allclose(u, u_ref, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(i_next, i_ref, rtol=1e-13, atol=1e-15)
    twin = pickle.loads(pickle.dumps(kernel))
    args = (x, integral, ref, D, S, 3, scale)
    assert np.array_equal(twin.step(*args)[0], kernel.step(*args)[0])


def test_the_native_lipm_kernels_refuse_bad_arrays_by_name():
    nat = native.load()
    obs = nat.LipmObserver(A0, A0, L, 0.01)
    with pytest.raises(ValueError, match=r"x_obs must have shape \(3, 2\), got \(2, 2\)"):
        obs.correct(np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((3, 2)), True)
    with pytest.raises(ValueError, match="delay >= 1"):
        obs.correct(np.zeros((2, 2)), np.zeros((3, 2)), np.zeros((0, 2)), True)
    frozen = np.zeros((3, 2))
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="inputs must be writeable"):
        obs.advance(np.zeros((3, 2)), np.zeros(2), frozen, np.zeros((3, 2)))
    with pytest.raises(TypeError):  # a buffer the kernel would only write a copy of
        obs.advance(np.zeros((3, 2)), np.zeros(2), np.zeros((3, 2), dtype=np.float32), np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"L must have shape \(3, 2\)"):
        nat.LipmObserver(A0, A0, np.zeros((2, 3)), 0.01)
    pre = nat.LipmPreview(GAINS.GI, GAINS.Gx, GAINS.Gd)
    ref = np.zeros((GAINS.horizon + 1, 2))
    with pytest.raises(ValueError, match="ref must hold at least N \\+ 2 = 102 frames"):
        pre.step(np.zeros((3, 2)), np.zeros(2), ref, np.zeros(len(ref)), np.zeros((len(ref), 2)), 0, 0.0)
    ref = np.zeros((200, 2))
    with pytest.raises(ValueError, match=r"S must have shape \(200, 2\)"):
        pre.step(np.zeros((3, 2)), np.zeros(2), ref, np.zeros(200), np.zeros((199, 2)), 0, 40.0)
    with pytest.raises(ValueError, match="frame k must be >= 0"):
        pre.step(np.zeros((3, 2)), np.zeros(2), ref, np.zeros(200), np.zeros((200, 2)), -1, 40.0)
