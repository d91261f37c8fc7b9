"""The delay-compensated observer: eq. 14 without delay, error decay through the delay, and the lag check that
fixed the walker's observer weights (a position-controlled robot's measured ZMP lags the model's)."""

from collections import deque

import numpy as np
import pytest

from walker.control.delayed_observer import DelayedObserver
from walker.errors import ConfigError
from walker.lipm import LipmParams, ObserverWeights, PreviewWeights, observer_gain, preview_gains
from walker.lipm.preview import PreviewController

LIPM = LipmParams(dt=0.01, com_height=0.26)
GAINS = preview_gains(LIPM, PreviewWeights(horizon=100, Qe=1.0, Qx=0.0, R=1e-6))
A0 = GAINS.model.A0


def _L(ql, ro=(1.0, 1.0)):
    return observer_gain(LIPM, ObserverWeights(Ql=np.diag(ql), Ro=np.diag(ro)))


def test_without_delay_it_is_eq_14():
    L = _L((1.0, 1.0, 1.0))
    x0 = np.array([[0.01, -0.02], [0.1, 0.0], [0.0, 0.03]])
    obs = DelayedObserver(A0, LIPM.dt, L, 0, x0)
    delta = obs.error(np.array([0.012, -0.018]), np.array([0.004, 0.02]))
    e, e_now, dT = obs.correct(delta)
    u = np.array([0.3, -0.1])
    x1 = obs.advance(u)
    expected = A0 @ x0 + L @ delta
    expected[2] += LIPM.dt * u
    np.testing.assert_allclose(x1, expected, rtol=0, atol=1e-15)
    assert dT == 0 and np.array_equal(e, e_now)


@pytest.mark.parametrize("delay", [1, 3, 5])
def test_a_d_frame_old_measurement_of_a_lipm_is_tracked_with_the_undelayed_error_dynamics(delay):
    """True LIPM driven by known inputs, measured d frames late, observer started 2 cm off: the error of the
    delayed-line state decays exactly like eig(A0 - L Cm), and x_hat(k) equals the true state once it has."""
    L = _L((1.0, 1.0, 1.0))
    rng = np.random.default_rng(delay)
    x_true = np.zeros((3, 1))
    obs = DelayedObserver(A0, LIPM.dt, L, delay, x_true + np.array([[0.02], [0.0], [0.0]]))
    history = deque([x_true.copy()] * (delay + 1), maxlen=delay + 1)
    for _ in range(400):
        old = history[0]  # the true state of d frames ago
        obs.correct(obs.error(old[0], old[2]))
        u = rng.normal(scale=0.05, size=1)
        obs.advance(u)
        x_true = A0 @ x_true
        x_true[2] += LIPM.dt * u
        history.append(x_true.copy())
    np.testing.assert_allclose(obs.x_hat, x_true, atol=1e-9)


def _lagged_walk(ql, lag, ro=(1.0, 1.0), delay=3, seconds=10.0):
    """Closed loop: the robot follows the controller's own (c, p) with ``lag`` frames, the sensors report it
    ``delay`` frames late; preview control of a lateral walking reference (+-5 cm, 1 s steps)."""
    obs = DelayedObserver(A0, LIPM.dt, _L(ql, ro), delay, np.zeros((3, 1)))
    pc = PreviewController(GAINS)
    n = int(seconds / LIPM.dt)
    frames = np.arange(n + 102)
    ref = (np.where((frames // 50) % 2 == 0, 0.05, -0.05) * (frames >= 100))[:, None]
    integral = pc.rest_integral(obs.x_hat, ref[0])
    commanded = deque([np.zeros((3, 1))] * (lag + delay + 1), maxlen=lag + delay + 1)
    worst = 0.0
    for k in range(n):
        y = commanded[0]  # what the robot did lag frames after the command, read delay frames later
        obs.correct(obs.error(y[0], y[2]))
        u, integral = pc.step(obs.x_hat, integral, ref[k : k + GAINS.horizon + 2])
        commanded.append(obs.advance(u).copy())
        worst = max(worst, float(np.max(np.abs(obs.x_hat))))
        if worst > 10.0:
            break
    return worst


BOUNDED = 0.5  # [m, m/s] the states of the +-5 cm walk stay below this (0.28 without lag)


@pytest.mark.parametrize("lag", [1, 2, 3])
def test_with_almost_no_weight_on_the_zmp_state_unmodelled_lag_stays_bounded(lag):
    assert _lagged_walk((1.0, 1.0, 1e-6), lag) < BOUNDED


@pytest.mark.parametrize("ro", [(1.0, 1.0), (100.0, 100.0)])
def test_correcting_the_zmp_state_from_a_lagging_zmp_diverges_with_one_frame_of_lag(ro):
    assert _lagged_walk((1.0, 1.0, 1.0), 0, ro=ro) < BOUNDED  # no lag: fine
    assert _lagged_walk((1.0, 1.0, 1.0), 1, ro=ro) > 10.0


def test_the_walker_default_weights_are_stable_with_five_frames_of_lag():
    # Ro = 100 (WalkerConfig default) keeps lags up to 5 frames bounded; with Ro = 1, 5 frames diverge
    for lag in (1, 3, 5):
        assert _lagged_walk((1.0, 1.0, 1e-6), lag, ro=(100.0, 100.0)) < BOUNDED
    assert _lagged_walk((1.0, 1.0, 1e-6), 5, ro=(1.0, 1.0)) > 10.0


def test_bad_delay_is_rejected():
    with pytest.raises(ConfigError, match=r"observer delay = -1; valid range is integers >= 0 frames"):
        DelayedObserver(A0, 0.01, _L((1.0, 1.0, 1.0)), -1, np.zeros((3, 1)))


@pytest.mark.parametrize("delay", [1, 2, 3, 4])
def test_stored_dt_u_equals_the_plain_predictor_bit_for_bit(delay):
    # the plain form: b u(k - d + j) recomputed from the sent inputs at every correction
    L = _L((1.0, 1.0, 1.0))
    rng = np.random.default_rng(delay)
    x0 = rng.normal(scale=0.01, size=(3, 2))
    obs = DelayedObserver(A0, LIPM.dt, L, delay, x0)
    x_obs, x_hat, inputs = x0.copy(), x0.copy(), deque([np.zeros(2)] * delay, maxlen=delay)
    A_pred = np.linalg.matrix_power(A0, delay - 1)
    for _ in range(20):
        delta = rng.normal(scale=1e-3, size=(2, 2))
        e, e_now, _ = obs.correct(delta)
        e_plain = L @ delta
        x = A0 @ x_obs + e_plain
        x[2] += LIPM.dt * inputs[0]
        x_obs = x
        for u_past in list(inputs)[1:]:
            x = A0 @ x
            x[2] += LIPM.dt * u_past
        x_hat = x
        assert np.array_equal(obs.x_obs, x_obs) and np.array_equal(obs.x_hat, x_hat)
        assert np.array_equal(e, e_plain) and np.array_equal(e_now, A_pred @ e_plain)
        u = rng.normal(size=2)
        x_next = A0 @ x_hat
        x_next[2] += LIPM.dt * u
        inputs.append(u.copy())
        assert np.array_equal(obs.advance(u), x_next)


def test_correct_without_e_now_leaves_the_same_state():
    L = _L((1.0, 1.0, 1.0))
    x0 = np.array([[0.01, -0.02], [0.1, 0.0], [0.0, 0.03]])
    a, b = DelayedObserver(A0, LIPM.dt, L, 3, x0), DelayedObserver(A0, LIPM.dt, L, 3, x0)
    for k in range(5):
        delta = np.full((2, 2), 1e-3 * (k + 1))
        (ea, na, ta), (eb, nb, tb) = a.correct(delta), b.correct(delta, now=False)
        assert nb is None and na is not None and ta == tb and np.array_equal(ea, eb)
        assert np.array_equal(a.x_hat, b.x_hat) and np.array_equal(a.x_obs, b.x_obs)
        assert np.array_equal(a.advance(np.array([0.1, -0.2])), b.advance(np.array([0.1, -0.2])))
