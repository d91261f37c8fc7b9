"""The IMU orientation filter: it follows the gyro without lag, averages the reported orientation's noise, and
starts, restarts and fails as documented."""

from __future__ import annotations

import math

import numpy as np
import pytest

from walker.errors import ConfigError, SimulationError
from walker.estimation.orientation import OrientationFilter
from walker.model.joint_map import quat_wxyz_to_matrix
from walker.sim.sensor_model import quat_mul

DT = 0.01


def rotation(v) -> np.ndarray:
    """The (w, x, y, z) quaternion of rotation vector ``v``."""
    v = np.asarray(v, dtype=float)
    a = float(np.linalg.norm(v))
    if a == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[math.cos(a / 2)], math.sin(a / 2) * v / a])


def angle_between(a: np.ndarray, b: np.ndarray) -> float:
    """[rad] the angle of the rotation from ``a`` to ``b`` (either sign, any norm; atan2 keeps small angles exact)."""
    d = quat_mul(np.asarray(a) * [1, -1, -1, -1], b)
    return 2.0 * math.atan2(float(np.linalg.norm(d[1:])), abs(float(d[0])))


def test_zero_time_constant_passes_the_reported_orientation_through():
    f = OrientationFilter(0.0)
    quat = rotation([0.1, -0.2, 0.3])
    assert f.update(0.0, quat, np.array([1.0, 2.0, 3.0])) is quat
    assert f.update(0.01, quat, np.zeros(3)) is quat


def test_a_turn_at_a_constant_body_rate_is_followed_from_the_gyro_without_lag():
    # the report lags nothing either, so a filter that ignored the gyro would still be pulled back by it: the
    # check below is that the gyro carries the turn between the reports (a 0.5 rad/s turn, 5 mrad per tick)
    q0 = rotation([0.05, -0.1, 0.4])
    w = np.array([0.3, -0.2, 0.5])  # [rad/s] in the body frame
    f = OrientationFilter(0.2)
    worst = 0.0
    for k in range(200):
        true = quat_mul(q0, rotation(w * DT * k))
        worst = max(worst, angle_between(f.update(DT * k, true, w), true))
    assert worst < 1e-12
    # the same turn with the gyro in the world frame's reading (the wrong frame) is followed only by the pull
    # towards the report, lagging by a few milliradians: the frame convention matters
    f = OrientationFilter(0.2)
    w_world = quat_wxyz_to_matrix(q0) @ w
    lag = 0.0
    for k in range(200):
        true = quat_mul(q0, rotation(w * DT * k))
        lag = max(lag, angle_between(f.update(DT * k, true, w_world), true))
    assert lag > 1e-3


@pytest.mark.parametrize("tau", [0.05, 0.2])
def test_the_reported_orientations_noise_is_averaged_over_the_time_constant(tau):
    # a torso swaying at 1 Hz about a fixed tilted body axis (so its body rate is exactly the axis times the
    # angle's rate), reported with 2 mrad of noise per axis (the simulated IMU's), gyro noise 5 mrad/s
    rng = np.random.default_rng(3)
    q0 = rotation([0.02, 0.05, 1.0])
    axis = np.array([0.6, 0.8, 0.0])
    f = OrientationFilter(tau)
    raw, filtered = [], []
    for k in range(2000):
        t = DT * k
        true = quat_mul(q0, rotation(axis * 0.05 * math.sin(2 * math.pi * t)))
        rate = axis * 0.05 * 2 * math.pi * math.cos(2 * math.pi * t)
        reported = quat_mul(true, rotation(rng.normal(0.0, 0.002, 3)))
        est = f.update(t, reported, rate + rng.normal(0.0, 0.005, 3))
        if k >= 100:
            raw.append(angle_between(reported, true))
            filtered.append(angle_between(est, true))
    rms_raw, rms = (float(np.sqrt(np.mean(np.square(e)))) for e in (raw, filtered))
    # exponential averaging of white noise keeps sqrt(alpha / (2 - alpha)) of it, alpha = dt / (tau + dt); the
    # gyro's noise integrates over ~1 / alpha ticks on top (0.1-0.3 mrad), so allow half as much again
    alpha = DT / (tau + DT)
    assert rms < 1.5 * math.sqrt(alpha / (2 - alpha)) * rms_raw
    assert rms_raw == pytest.approx(0.002 * math.sqrt(3), rel=0.1)


def test_the_estimate_starts_as_the_running_mean_of_the_reports():
    f = OrientationFilter(1.0)
    a, b, c = rotation([0.01, 0.0, 0.0]), rotation([0.0, 0.02, 0.0]), rotation([0.0, 0.0, 0.03])
    assert np.allclose(f.update(0.0, a, np.zeros(3)), a, atol=1e-15)  # the first report alone
    # the second halves the way to the second report
    half = quat_mul(a, rotation(0.5 * _log(quat_mul(a * [1, -1, -1, -1], b))))
    assert np.allclose(f.update(DT, b, np.zeros(3)), half, atol=1e-15)
    # the third takes a third of the way to it (small rotations: about the mean of the three)
    est = f.update(2 * DT, c, np.zeros(3))
    assert angle_between(est, rotation([0.01 / 3, 0.02 / 3, 0.01])) < 1e-4


def _log(q: np.ndarray) -> np.ndarray:
    s = float(np.linalg.norm(q[1:]))
    return np.zeros(3) if s == 0.0 else 2 * math.atan2(s, q[0]) * q[1:] / s


def test_a_repeated_time_keeps_the_estimate_and_an_earlier_one_restarts_it():
    f = OrientationFilter(0.5)
    a, b = rotation([0.1, 0.0, 0.0]), rotation([0.0, 0.1, 0.0])
    f.update(0.0, a, np.zeros(3))
    e1 = f.update(DT, a, np.zeros(3))
    assert np.array_equal(f.update(DT, b, np.zeros(3)), e1)  # the same record time: nothing new
    assert np.allclose(f.update(0.0, b, np.zeros(3)), b, atol=1e-15)  # time went back (a reset): start anew
    f.reset()
    assert np.allclose(f.update(5.0, a, np.zeros(3)), a, atol=1e-15)


def test_quaternions_of_either_sign_and_any_norm_are_the_same_orientation():
    f, g = OrientationFilter(0.1), OrientationFilter(0.1)
    a = rotation([0.2, -0.1, 0.05])
    for k in range(5):
        b = quat_mul(a, rotation([0.001 * k, 0.0, 0.002]))
        ea = f.update(DT * k, b, np.zeros(3))
        eb = g.update(DT * k, -3.0 * b, np.zeros(3))
    assert angle_between(ea, eb) < 1e-14


def test_bad_settings_and_records_name_what_is_wrong():
    with pytest.raises(
        ConfigError, match=r"walker.orientation_time_constant = -0.1 s is out of range; valid range is \[0, 10\] s"
    ):
        OrientationFilter(-0.1, "walker.orientation_time_constant")
    f = OrientationFilter(0.1)
    with pytest.raises(SimulationError, match=r"IMU record at t = 0.5 s: the orientation .* must be finite"):
        f.update(0.5, np.array([np.nan, 0.0, 0.0, 0.0]), np.zeros(3))
    with pytest.raises(SimulationError, match=r"non-zero quaternion"):
        f.update(0.5, np.zeros(4), np.zeros(3))
    with pytest.raises(SimulationError, match=r"the rate \[0.0, inf, 0.0\]"):
        f.update(0.5, rotation([0.0, 0.0, 0.1]), np.array([0.0, np.inf, 0.0]))
