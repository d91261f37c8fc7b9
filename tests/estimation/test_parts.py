"""The estimation building blocks on their own: ZMP from FSRs, support hysteresis, filtered velocity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from walker.errors import ConfigError
from walker.estimation import FilteredDifference, SupportTracker, measure_zmp

SQUARE = np.array([[0.1, 0.05, 0.0], [0.1, -0.05, 0.0], [-0.1, 0.05, 0.0], [-0.1, -0.05, 0.0]])


def test_zmp_is_the_force_weighted_mean_of_all_fsr_points():
    rng = np.random.default_rng(0)
    fl, fr = rng.uniform(0, 20, 4), rng.uniform(0, 20, 4)
    pl, pr = SQUARE + np.array([0.3, 0.1, 0.0]), SQUARE + np.array([0.35, -0.1, 0.01])
    m = measure_zmp(fl, fr, pl, pr)
    naive = sum(f * p for f, p in zip(np.r_[fl, fr], np.r_[pl, pr], strict=True)) / (fl.sum() + fr.sum())
    assert np.allclose(m.zmp, naive[:2], atol=1e-15)
    assert np.allclose(m.left.cop, fl @ pl / fl.sum()) and np.allclose(m.right.cop, fr @ pr / fr.sum())
    # the ZMP lies on the segment between the feet's CoPs, at the load ratio
    lam = fr.sum() / (fl.sum() + fr.sum())
    assert np.allclose(m.zmp, ((1 - lam) * m.left.cop + lam * m.right.cop)[:2])
    # equal forces on the four corners put the CoP at the centre
    assert np.allclose(measure_zmp(np.ones(4), np.zeros(4), SQUARE, SQUARE).left.cop, 0.0)


def test_zmp_thresholds_and_errors():
    m = measure_zmp(np.zeros(4), np.full(4, 0.2), SQUARE, SQUARE, min_force=1.0)
    assert m.zmp is None and not m.in_contact and m.total_force == pytest.approx(0.8)
    m = measure_zmp([0.1, 0, 0, 0], [5, 5, 5, 5], SQUARE + np.array([0.0, 0.2, 0.0]), SQUARE, min_force=1.0)
    assert m.left.cop is None and m.right.in_contact
    # a foot below threshold has no CoP of its own but its small load still counts in the ZMP
    assert m.zmp == pytest.approx(np.array([0.1, 0.25]) * 0.1 / 20.1)
    with pytest.raises(ConfigError, match="got 3 FSR readings for 4 FSR positions"):
        measure_zmp(np.ones(3), np.ones(4), SQUARE, SQUARE)


def test_support_tracker_switches_only_outside_the_hysteresis_band():
    tr = SupportTracker(hysteresis=0.15)
    seq = [(70, 30), (40, 60), (36, 64), (34, 66), (50, 50), (64, 36), (66, 34), (0, 0), (0.1, 0.2)]
    out = [tr.update(a, b) for a, b in seq]
    assert [s for s, _ in out] == ["left", "left", "left", "right", "right", "right", "left", "left", "left"]
    assert [c for _, c in out] == [False, False, False, True, False, False, True, False, False]
    assert SupportTracker(initial="right").update(0, 0) == ("right", False)
    with pytest.raises(
        ConfigError, match=r"SupportTracker.hysteresis = 0.5 is out of range; valid range is \(0, 0.5\)"
    ):
        SupportTracker(hysteresis=0.5)


def test_filtered_difference_follows_a_ramp_with_the_first_order_step_response():
    fc, dt, v = 5.0, 0.01, np.array([0.2, -0.1])
    f = FilteredDifference(fc)
    a = dt / (dt + 1 / (2 * math.pi * fc))
    assert np.array_equal(f.update(0.0, [1.0, 2.0]), [0.0, 0.0])
    for k in range(1, 40):
        out = f.update(k * dt, np.array([1.0, 2.0]) + v * k * dt)
        assert np.allclose(out, v * (1 - (1 - a) ** k), atol=1e-12)
    # a held sample (a reference jump) does not disturb the velocity
    before = f.velocity.copy()
    assert np.array_equal(f.update(40 * dt, [50.0, 50.0], hold=True), before)
    assert np.allclose(f.update(41 * dt, np.array([50.0, 50.0]) + v * dt), before + a * (v - before))
    with pytest.raises(ConfigError, match="time must increase"):
        f.update(41 * dt, [0.0, 0.0])
    with pytest.raises(ConfigError, match="cutoff_hz = 0 Hz is out of range"):
        FilteredDifference(0)


def test_splitting_a_force_over_the_fsrs_inverts_the_cop():
    from walker.estimation import split_force_over_fsrs

    nao_left = np.array([[0.07025, 0.0299], [0.07025, -0.0231], [-0.03025, 0.0299], [-0.02965, -0.0191]])
    rng = np.random.default_rng(4)
    for _ in range(20):
        cop = rng.uniform([-0.02, -0.012], [0.06, 0.022])  # inside the FSR quadrilateral
        f = split_force_over_fsrs(25.0, cop, nao_left)
        assert np.all(f >= 0) and f.sum() == pytest.approx(25.0)
        pts = np.column_stack([nao_left, np.zeros(4)])
        m = measure_zmp(f, np.zeros(4), pts, pts)
        assert np.allclose(m.left.cop[:2], cop, atol=1e-12)
    # beyond the toes the CoP saturates at the front edge of the FSRs
    f = split_force_over_fsrs(10.0, np.array([0.12, 0.0]), nao_left)
    cop = (f @ nao_left) / f.sum()
    assert np.all(f >= 0) and cop[0] == pytest.approx(0.07025, abs=1e-9)
    assert np.array_equal(split_force_over_fsrs(0.0, np.zeros(2), nao_left), np.zeros(4))
    with pytest.raises(ConfigError, match="at least 3 FSR points"):
        split_force_over_fsrs(1.0, np.zeros(2), nao_left[:2])


def test_clipped_zmp_fast_path_equals_measure_zmp_bit_for_bit():
    from walker.estimation.zmp import measure_zmp_clipped

    rng = np.random.default_rng(1)
    for i in range(300):
        # some feet in the air, some below threshold, some FSRs exactly zero after the clip
        fl = np.maximum(rng.normal(scale=[0.3, 5.0, 20.0][i % 3], size=4), 0.0)
        fr = np.maximum(rng.normal(scale=[20.0, 0.3, 0.0][i % 3], size=4), 0.0)
        pl, pr = SQUARE + rng.normal(scale=0.1, size=3), SQUARE + rng.normal(scale=0.1, size=3)
        a = measure_zmp(fl, fr, pl, pr, min_force=1.0)
        b = measure_zmp_clipped(fl, fr, pl, pr, float(fl.sum()), float(fr.sum()), min_force=1.0)
        assert (a.zmp is None) == (b.zmp is None) and (a.zmp is None or np.array_equal(a.zmp, b.zmp))
        for fa, fb in ((a.left, b.left), (a.right, b.right)):
            assert fa.force == fb.force and (fa.cop is None) == (fb.cop is None)
            assert fa.cop is None or np.array_equal(fa.cop, fb.cop)


def test_filtered_difference_float_path_equals_the_array_form_bit_for_bit():
    rng = np.random.default_rng(2)
    for shape in ((3,), (2,)):  # (3,) takes the float path, (2,) the array form
        f = FilteredDifference(10.0)
        t, t_prev, x_prev, v = 0.0, 0.0, None, None
        for i in range(50):
            t += float(rng.uniform(0.005, 0.015))
            x = rng.normal(size=shape)
            hold = i % 7 == 3
            out = f.update(t, x, hold=hold)
            if x_prev is None:
                v = np.zeros(shape)
            elif not hold:
                dt = t - t_prev
                a = dt / (dt + f.tau)
                v = v + a * ((x - x_prev) / dt - v)
            t_prev, x_prev = t, x
            assert np.array_equal(out, v)


def test_quaternion_matrix_float_normalisation_equals_the_array_division():
    from walker.model.joint_map import quat_wxyz_to_matrix

    rng = np.random.default_rng(3)
    for _ in range(500):
        a = rng.normal(size=4) * rng.uniform(0.5, 2.0)
        w, x, y, z = (a / math.sqrt(float(a.dot(a)))).tolist()
        plain = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
        assert np.array_equal(quat_wxyz_to_matrix(a), plain)
