"""Tracking by the preview controller of eq. 6 (through the observed walk with no measured error)."""

from __future__ import annotations

import numpy as np

from walker.lipm import PreviewController, simulate_observed_walk


def _run(lipm, gains, L, ref):
    z = np.zeros_like(ref)
    return simulate_observed_walk(lipm, gains, L, ref, z, z)


def test_constant_reference_is_held_exactly(lipm, gains, L):
    ref = np.full(300, 0.031)
    log = _run(lipm, gains, L, ref)
    assert np.abs(log.zmp - ref).max() < 1e-15 and np.abs(log.com - ref).max() < 1e-15
    assert np.abs(log.com_vel).max() < 1e-15


def test_step_reference_has_zero_steady_state_error(lipm, gains, L):
    ref = np.where(np.arange(400) >= 150, 0.05, 0.0)
    log = _run(lipm, gains, L, ref)
    err = log.zmp - ref
    assert np.abs(err[-50:]).max() < 1e-9  # the integral term removes any offset
    assert abs(log.com[-1] - 0.05) < 1e-7 and abs(log.com_vel[-1]) < 1e-7
    # the preview anticipates the step: the ZMP error never exceeds 3 % of the 5 cm step
    assert np.abs(err).max() < 0.03 * 0.05


def test_walking_reference_is_tracked_within_half_a_millimetre(lipm, gains, L, walk_ref, undisturbed):
    err = undisturbed.zmp - walk_ref
    assert np.abs(err).max() < 5e-4  # reference swings +-5 cm at 0.35 s steps with 0.1 s transfers
    assert np.abs(undisturbed.com).max() < 0.05  # the CoM sways inside the feet


def test_eq6_read_literally_lags_the_reference(lipm, gains, walk_ref):
    # Eq. 6 as printed puts G_d(j) on p_ref(k + j). Run it by hand: it tracks far worse than the LQR optimum
    # walker implements (walker.lipm.preview docstring).
    A0, b, N = gains.model.A0, gains.model.b, gains.horizon
    buf = np.concatenate([walk_ref, np.repeat(walk_ref[-1:], N + 2)])
    x = np.array([walk_ref[0], 0.0, walk_ref[0]])
    integral, zmp = 0.0, []
    for k in range(len(walk_ref)):
        zmp.append(x[2])
        integral += x[2] - buf[k]
        x = A0 @ x + b * (-gains.GI * integral - gains.Gx @ x - gains.Gd @ buf[k : k + N + 1])
    assert np.abs(np.array(zmp) - walk_ref).max() > 0.015


def test_controller_is_linear_and_planes_are_independent(lipm, gains, L, walk_ref):
    other = 0.04 * np.sin(np.arange(len(walk_ref)) * 0.03) ** 2  # a sagittal-like second plane
    both = np.column_stack([walk_ref, other])
    z = np.zeros_like(both)
    log2 = simulate_observed_walk(lipm, gains, L, both, z, z)
    a = _run(lipm, gains, L, walk_ref)
    bb = _run(lipm, gains, L, other)
    assert np.allclose(log2.zmp[:, 0], a.zmp, rtol=0, atol=1e-14)
    assert np.allclose(log2.zmp[:, 1], bb.zmp, rtol=0, atol=1e-14)
    s = _run(lipm, gains, L, walk_ref + 2.0 * other)
    assert np.allclose(s.zmp, a.zmp + 2.0 * bb.zmp, rtol=0, atol=1e-13)


def test_preview_step_is_pure(gains):
    ctrl = PreviewController(gains)
    x = np.array([[0.01, 0.0], [0.1, 0.0], [0.02, 0.0]])
    integral = np.array([0.001, 0.0])
    window = np.linspace(0, 0.05, 2 * (gains.horizon + 2)).reshape(-1, 2)
    before = (x.copy(), integral.copy(), window.copy())
    u1, i1 = ctrl.step(x, integral, window)
    u2, i2 = ctrl.step(x, integral, window)
    assert np.array_equal(u1, u2) and np.array_equal(i1, i2)
    assert all(np.array_equal(p, q) for p, q in zip(before, (x, integral, window), strict=True))
    expect = -gains.GI * (integral + x[2] - window[0]) - gains.Gx @ x - gains.Gd @ window[1:]
    assert np.array_equal(u1, expect)


def test_runs_are_deterministic(lipm, gains, L, walk_ref):
    a, b = _run(lipm, gains, L, walk_ref), _run(lipm, gains, L, walk_ref)
    assert np.array_equal(a.zmp, b.zmp) and np.array_equal(a.com, b.com)
