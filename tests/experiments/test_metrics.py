"""Metrics on synthetic logs whose answers are known."""

from __future__ import annotations

import numpy as np
import pytest

from walker.errors import ConfigError
from walker.experiments.metrics import StabilityCriteria, push_metrics, push_window, walk_metrics


def _log(error_by_step: dict[int, float], n_steps: int = 8, push_at: float = 2.0, step_s: float = 1.0):
    dt = 0.01
    t = np.arange(int(n_steps * step_s / dt)) * dt
    steps = np.floor(t / step_s)
    err = np.array([error_by_step.get(int(s), 0.0) for s in steps])
    zeros = np.zeros_like(t)
    push = np.where((t >= push_at) & (t < push_at + 0.01 - 1e-9), 1000.0, 0.0)
    return {
        "t": t,
        "zmp_ref_x": zeros,
        "zmp_ref_y": 0.05 * np.sin(t),
        "zmp_x": zeros,
        "zmp_y": 0.05 * np.sin(t) + err,
        "com_x": 0.05 * t,
        "com_y": zeros,
        "com_ref_x": 0.05 * t,
        "com_ref_y": zeros,
        "step_index": steps,
        "push_fx": zeros,
        "push_fy": push,
        "step_mod_x": zeros,
        "step_mod_y": np.where(t > 2.5, -0.03, 0.0),
    }


def test_steps_to_stabilize_counts_support_phases_after_the_push():
    log = _log({2: 0.05, 3: 0.04, 4: 0.03})  # pushed in step 2, steps 3 and 4 still above 2.5 cm RMS
    m = push_metrics(log, fell=False, impulse_Ns=10.0)
    assert m["steps_to_stabilize"] == 3 and m["time_to_stabilize_s"] == pytest.approx(3.0)
    quick = push_metrics(_log({2: 0.05}), fell=False, impulse_Ns=10.0)
    assert quick["steps_to_stabilize"] == 1 and quick["time_to_stabilize_s"] == pytest.approx(1.0)
    assert quick["zmp_error_integral_after_push"] == pytest.approx(0.05 * 1.0)
    assert m["zmp_error_integral_after_push"] == pytest.approx(0.09)  # 2 s window: steps 2 and 3
    assert m["max_step_modification_m"] == pytest.approx(0.03)
    assert push_window(log) == pytest.approx((2.0, 2.01))


def test_a_fall_or_an_unfinished_recovery_never_counts_as_stabilized():
    assert np.isnan(push_metrics(_log({2: 0.05}), fell=True, impulse_Ns=1.0)["steps_to_stabilize"])
    never = _log({s: 0.05 for s in range(2, 8)})
    assert np.isnan(push_metrics(never, fell=False, impulse_Ns=1.0)["steps_to_stabilize"])


def test_velocity_error_also_gates_stability():
    log = _log({2: 0.05})
    log["com_y"] = np.clip(0.1 * (log["t"] - 3.0), 0.0, 0.09)  # 0.1 m/s drift in step 3 (RMS ~0.095), still from 3.9 s
    m = push_metrics(log, fell=False, impulse_Ns=1.0, criteria=StabilityCriteria(com_velocity_error=0.05))
    assert m["steps_to_stabilize"] == 2


def test_walk_metrics_and_missing_columns():
    m = walk_metrics(_log({1: 0.01}))
    assert m["max_zmp_error_m"] == pytest.approx(0.01) and m["steps"] == 7
    with pytest.raises(ConfigError, match="log lacks column.*zmp_x"):
        walk_metrics({"t": [0.0]})
