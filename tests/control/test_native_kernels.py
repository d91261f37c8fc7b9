"""The walker with its native kernels (WalkerConfig.kernels = "native") walks as with the Python ones."""

from __future__ import annotations

import numpy as np

from walker.bench.walk_loop import run_walk
from walker.control import WalkerConfig
from walker.gait import WalkCommand

COLUMNS = ("com_true_x", "com_true_y", "com_true_z", "zmp_x", "zmp_y", "zmp_true_x", "com_x", "com_ref_x", "obs_zmp_y")


def test_a_walk_with_native_kernels_equals_the_python_kernels_walk_within_rounding():
    # 10 cm/s with 0.5 s steps: single and double support, touch-downs, the velocity and compliance feedforwards
    command = WalkCommand(speed_x=0.10, step_duration=0.5)
    runs = {k: run_walk(command, 3.0, config=WalkerConfig(kernels=k), probe=False)[0] for k in ("python", "native")}
    py, nat = runs["python"], runs["native"]
    assert py.status == nat.status == "ok"
    assert np.array_equal(py.columns["ik_iterations"], nat.columns["ik_iterations"])
    assert np.array_equal(py.columns["support"], nat.columns["support"])
    worst = {c: float(np.nanmax(np.abs(py.columns[c] - nat.columns[c]))) for c in COLUMNS}
    # rounding-level differences in the IK (1e-15 m) pass through contact physics; they stay far below a micrometre
    assert max(worst.values()) < 1e-9, worst
    assert max(worst.values()) > 0.0  # two implementations, not one run twice


def test_the_native_kernels_walk_is_deterministic_bit_for_bit():
    command = WalkCommand(speed_x=0.10, step_duration=0.5)
    a, b = (run_walk(command, 3.0, config=WalkerConfig(kernels="native"), seed=3)[0].columns for _ in range(2))
    assert a.keys() == b.keys()
    for c in a:
        assert np.array_equal(a[c], b[c], equal_nan=True), c
