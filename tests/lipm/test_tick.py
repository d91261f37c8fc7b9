"""The fast control tick equals the plain-Python reference tick."""

from __future__ import annotations

import numpy as np
import pytest

from walker.lipm import Lunge, LungePlanner, ObservedPreviewController, ReferenceTick


@pytest.mark.parametrize("lunges", [(), (Lunge(120, 0.8), Lunge(190, 0.2)), (Lunge(101, 0.3), Lunge(400, 0.7))])
@pytest.mark.parametrize("variant", ["paper", "no_identity"])
def test_fast_tick_equals_reference_tick(gains, L, lunges, variant):
    planner = LungePlanner(gains, lunges, variant) if lunges else None
    fast = ObservedPreviewController(gains, L, planner)
    slow = ReferenceTick(gains, L, planner)
    rng = np.random.default_rng(11)
    N = gains.horizon
    for k in (95, 100, 118, 150, 250):
        x = rng.normal(scale=0.02, size=(3, 2))
        integral = rng.normal(scale=0.01, size=2)
        window = rng.normal(scale=0.05, size=(N + 2, 2))
        delta = rng.normal(scale=0.01, size=(2, 2))
        u, xn, integ, e, shares = fast.step(x, integral, window, delta, k)
        u2, xn2, integ2, e2, shares2 = slow.step(x.tolist(), integral.tolist(), window.tolist(), delta.tolist(), k)
        assert np.allclose(u, u2, rtol=1e-12, atol=1e-12)
        assert np.allclose(xn, xn2, rtol=1e-12, atol=1e-15)
        assert np.allclose(integ, integ2, rtol=1e-15, atol=0)
        assert np.allclose(e, e2, rtol=1e-14, atol=0)
        assert [s.frame for s in shares] == [f for f, _ in shares2]
        for s, (_, m2) in zip(shares, shares2, strict=True):
            assert np.allclose(s.m, m2, rtol=1e-12, atol=0)
        if lunges:
            assert shares  # a measured error is always corrected somewhere (objective 3)


def test_fast_tick_does_not_touch_its_inputs(gains, L):
    fast = ObservedPreviewController(gains, L, LungePlanner(gains, [Lunge(50, 1.0)]))
    x = np.ones((3, 2)) * 0.01
    integral = np.zeros(2)
    window = np.ones((gains.horizon + 2, 2)) * 0.02
    delta = np.ones((2, 2)) * 0.001
    copies = [a.copy() for a in (x, integral, window, delta)]
    fast.step(x, integral, window, delta, 10)
    assert all(np.array_equal(a, b) for a, b in zip((x, integral, window, delta), copies, strict=True))
