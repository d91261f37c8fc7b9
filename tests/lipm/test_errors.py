"""Bad input raises ConfigError naming the field and the valid range."""

from __future__ import annotations

import numpy as np
import pytest

from walker.errors import ConfigError
from walker.lipm import (
    LipmParams,
    Lunge,
    LungePlanner,
    ObserverWeights,
    PreviewWeights,
    lunge_gain,
    preview_gains,
    simulate_observed_walk,
)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": 0.0}, r"LipmParams.dt = 0.0 s is out of range; valid range is \(0, inf\) s"),
        ({"dt": -0.01}, r"LipmParams.dt = -0.01 s is out of range; valid range is \(0, inf\) s"),
        ({"com_height": 0.0}, r"LipmParams.com_height = 0.0 m is out of range; valid range is \(0, inf\) m"),
        ({"com_height": -1}, r"LipmParams.com_height = -1 m is out of range"),
        ({"dt": float("nan")}, r"LipmParams.dt must be a finite number, got nan"),
        ({"gravity": 0}, r"LipmParams.gravity = 0 m/s\^2 is out of range; valid range is \(0, inf\)"),
    ],
)
def test_lipm_params(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        LipmParams(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"horizon": 3},
            r"PreviewWeights.horizon = 3 frames is out of range; valid range is \[4, inf\) frames",
        ),
        ({"horizon": 10.5}, r"PreviewWeights.horizon must be an integer number of frames, got 10.5"),
        ({"R": 0.0}, r"PreviewWeights.R = 0.0 is out of range; valid range is \(0, inf\)"),
        ({"Qe": -1.0}, r"PreviewWeights.Qe = -1.0 is out of range; valid range is \(0, inf\)"),
        ({"Qx": -1e-3}, r"PreviewWeights.Qx = -0.001 is out of range; valid range is \[0, inf\)"),
        ({"R": float("nan")}, r"PreviewWeights.R must be a finite number"),
    ],
)
def test_preview_weights(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        PreviewWeights(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"Ql": -np.eye(3)},
            r"ObserverWeights.Ql must be positive semidefinite; smallest eigenvalue is -1, "
            r"valid range is \[0, inf\)",
        ),
        (
            {"Ro": np.diag([1.0, 0.0])},
            r"ObserverWeights.Ro must be positive definite; smallest eigenvalue is 0, "
            r"valid range is \(0, inf\)",
        ),
        ({"Ro": np.array([[1.0, 2.0], [0.0, 1.0]])}, r"ObserverWeights.Ro must be symmetric"),
        ({"Ql": np.eye(2)}, r"ObserverWeights.Ql must have shape \(3, 3\), got \(2, 2\)"),
        ({"Ql": np.full((3, 3), np.nan)}, r"ObserverWeights.Ql must be finite everywhere; 9 of 9 entries"),
    ],
)
def test_observer_weights(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        ObserverWeights(**kwargs)


def test_semidefinite_state_weight_is_accepted():
    assert ObserverWeights(Ql=np.diag([1.0, 0.0, 1.0])).Ql[1, 1] == 0.0


@pytest.mark.parametrize(
    ("t", "message"),
    [
        (2, r"lunge_gain.t = 2 frames is out of range; valid range is \[3, 100\] frames"),
        (101, r"lunge_gain.t = 101 frames is out of range; valid range is \[3, 100\] frames"),
        (3.5, r"lunge_gain.t must be an integer frame index, got 3.5"),
    ],
)
def test_lunge_gain_frame(gains, t, message):
    with pytest.raises(ConfigError, match=message):
        lunge_gain(gains, t)


def test_lunge_gain_variant(gains):
    with pytest.raises(
        ConfigError,
        match=r"lunge_gain.variant = 'nope' is not a valid choice; valid choices: "
        r"'paper', 'no_identity'",
    ):
        lunge_gain(gains, 5, variant="nope")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"frame": 10, "weight": 1.5}, r"Lunge.weight = 1.5 is out of range; valid range is \[0, 1\]"),
        ({"frame": 10, "weight": -0.1}, r"Lunge.weight = -0.1 is out of range; valid range is \[0, 1\]"),
        ({"frame": -1, "weight": 1.0}, r"Lunge.frame = -1 frames is out of range; valid range is \[0, inf\)"),
        ({"frame": 1.5, "weight": 1.0}, r"Lunge.frame must be an integer frame index, got 1.5"),
        ({"frame": 3, "weight": float("nan")}, r"Lunge.weight must be a finite number, got nan"),
    ],
)
def test_lunge(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        Lunge(**kwargs)


def test_planner_rejects_bad_plans(gains):
    with pytest.raises(ConfigError, match=r"lunge weights must sum to 1, got \[0.5, 0.2\]"):
        LungePlanner(gains, [Lunge(10, 0.5), Lunge(20, 0.2)])
    with pytest.raises(ConfigError, match=r"lunges must have strictly increasing frames, got \[20, 10\]"):
        LungePlanner(gains, [Lunge(20, 0.5), Lunge(10, 0.5)])
    with pytest.raises(ConfigError, match=r"LungePlanner.conditioning = 1 is out of range; valid range is \[0, 1\)"):
        LungePlanner(gains, [Lunge(20, 1.0)], conditioning=1)
    with pytest.raises(ConfigError, match=r"lunges\[0\] must be a Lunge, got tuple"):
        LungePlanner(gains, [(20, 1.0)])


def test_simulation_inputs(lipm, gains, L):
    ref, z = np.zeros(50), np.zeros(50)
    with pytest.raises(ConfigError, match=r"com_err has 49 frames but zmp_ref has 50; all arrays need the same length"):
        simulate_observed_walk(lipm, gains, L, ref, np.zeros(49), z)
    with pytest.raises(ConfigError, match=r"zmp_err has 51 frames but zmp_ref has 50"):
        simulate_observed_walk(lipm, gains, L, ref, z, np.zeros(51))
    bad = z.copy()
    bad[7] = np.nan
    with pytest.raises(ConfigError, match=r"zmp_ref must be finite everywhere; 1 of 50 entries are NaN or inf"):
        simulate_observed_walk(lipm, gains, L, bad, z, z)
    with pytest.raises(ConfigError, match=r"com_err must be finite everywhere"):
        simulate_observed_walk(lipm, gains, L, ref, bad, z)
    with pytest.raises(ConfigError, match=r"L must have shape \(3, 2\), got \(2, 3\)"):
        simulate_observed_walk(lipm, gains, L.T, ref, z, z)
    with pytest.raises(ConfigError, match=r"L must be finite everywhere"):
        simulate_observed_walk(lipm, gains, np.full((3, 2), np.nan), ref, z, z)
    with pytest.raises(ConfigError, match=r"gains were built for LipmParams\(dt=0.01"):
        simulate_observed_walk(LipmParams(dt=0.005), gains, L, ref, z, z)
    with pytest.raises(ConfigError, match=r"com_err \(50, 2\) and zmp_err \(50,\) must have the shape of zmp_ref"):
        simulate_observed_walk(lipm, gains, L, ref, np.zeros((50, 2)), z)
    with pytest.raises(ConfigError, match=r"preview_gains: weights must be a PreviewWeights, got dict"):
        preview_gains(lipm, {"horizon": 10})


def test_simulation_variant(lipm, gains, L):
    z = np.zeros(20)
    with pytest.raises(ConfigError, match=r"simulate_observed_walk.variant = 'x' is not a valid choice"):
        simulate_observed_walk(lipm, gains, L, z, z, z, variant="x")
