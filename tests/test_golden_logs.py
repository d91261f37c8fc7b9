"""Golden logs: a few short scenarios, their logs held to the stored ones.

Each scenario's log columns (those of :data:`COLUMNS` its plant logs) must equal ``tests/golden/<name>.npz`` to
1e-9 (the walker is deterministic; the tolerance only absorbs floating-point noise of another build of the same
code). A change of
behaviour that is meant shows here first: regenerate the files on purpose and put the metric differences the
regeneration prints into the commit message:

    WALKER_GOLDEN=regenerate python -m pytest -q tests/test_golden_logs.py -s
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from walker.experiments.run import run_scenario
from walker.experiments.scenario import load_scenario, walking

GOLDEN = Path(__file__).parent / "golden"
COLUMNS = (
    "zmp_x",
    "zmp_y",
    "zmp_ref_x",
    "zmp_ref_y",
    "com_x",
    "com_y",
    "com_true_x",
    "com_true_y",
    "obs_zmp_x",
    "obs_zmp_y",
    "step_mod_x",
    "step_mod_y",
    "foot_left_x",
    "foot_right_y",
)
TOLERANCE = 1e-9


def _scenarios() -> dict[str, object]:
    return {
        # the paper's gait in MuJoCo, from the stand to the third step
        "walk": walking(4.5),
        # a push to the right in MuJoCo that the lunge steps
        "push-lunge": load_scenario("largest-push").with_params({"duration": 3.2}),
        # the lateral single-support push with the capture point, on the 3D-LIPM plant
        "lipm-capture-point": load_scenario("lateral-single-support").with_params(
            {
                "duration": 4.0,
                "sim.plant": "lipm",
                "walker.servo_lead_frames": 0,
                "balance.strategy": "capture_point",
            }
        ),
    }


def _metrics(columns: dict[str, np.ndarray]) -> dict[str, float]:
    err = np.hypot(columns["zmp_x"] - columns["zmp_ref_x"], columns["zmp_y"] - columns["zmp_ref_y"])
    err = err[np.isfinite(err)]
    return {
        "median_zmp_error_mm": float(np.median(err) * 1e3),
        "p99_zmp_error_mm": float(np.percentile(err, 99) * 1e3),
        "final_com_x_mm": float(columns["com_true_x"][-1] * 1e3),
        "largest_step_mod_mm": float(np.abs(np.stack([columns["step_mod_x"], columns["step_mod_y"]])).max() * 1e3),
    }


@pytest.mark.parametrize("name", sorted(_scenarios()))
def test_the_log_equals_the_golden_one(name: str) -> None:
    outcome = run_scenario(_scenarios()[name], truth=True)  # type: ignore[arg-type]
    got = {c: np.asarray(outcome.columns[c], dtype=float) for c in COLUMNS if c in outcome.columns}
    path = GOLDEN / f"{name}.npz"
    if os.environ.get("WALKER_GOLDEN") == "regenerate":
        old = dict(np.load(path)) if path.exists() else None
        GOLDEN.mkdir(exist_ok=True)
        np.savez_compressed(path, status=np.array(outcome.status), **got)
        before = _metrics(old) if old is not None else {}
        for key, value in _metrics(got).items():
            print(f"golden {name}: {key} {before.get(key, float('nan')):.4f} -> {value:.4f}")
        return
    assert path.exists(), f"{path} is missing: regenerate it (module docstring)"
    golden = np.load(path)
    assert str(golden["status"]) == outcome.status
    assert sorted(got) == sorted(k for k in golden.files if k != "status")
    for c in got:
        g = golden[c]
        assert g.shape == got[c].shape, f"{c}: {got[c].shape} rows, golden {g.shape}"
        same_nan = np.array_equal(np.isnan(g), np.isnan(got[c]))
        diff = float(np.nanmax(np.abs(g - got[c]))) if g.size else 0.0
        assert same_nan and diff <= TOLERANCE, f"{name}: {c} differs from the golden log by {diff:.3g}"
