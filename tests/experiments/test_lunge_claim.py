"""The claim counter over a sweep summary: which pushes show fewer steps and a smaller ZMP error integral."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from walker.errors import ConfigError
from walker.experiments.lunge_claim import count_claim, write_report


def _summary(tmp_path, rows):
    cols = [
        "push.direction",
        "impulse_Ns",
        "balance.strategy",
        "balance.lunge_trigger",
        "seed",
        "status",
        "steps_to_stabilize",
        "zmp_error_integral_after_push",
    ]
    pd.DataFrame(rows, columns=cols).to_parquet(tmp_path / "summary.parquet")
    return tmp_path


ROWS = [
    # direction, impulse, strategy, trigger, seed, status, steps, integral
    (0.0, 1.0, "none", "correction", 0, "recovered", 1.0, 0.020),
    (0.0, 1.0, "lunge", "correction", 0, "recovered", 1.0, 0.025),  # worse integral
    (0.0, 1.0, "lunge", "deviation", 0, "recovered", 1.0, 0.0201),  # no worse
    (0.0, 2.0, "none", "correction", 0, "recovered", 4.0, 0.085),
    (0.0, 2.0, "lunge", "correction", 0, "recovered", 2.0, 0.074),  # the claim, not in the next step
    (0.0, 2.0, "lunge", "deviation", 0, "recovered", 1.0, 0.050),  # the claim, in the next step
    (0.0, 3.0, "none", "correction", 0, "fell", np.nan, 0.2),
    (0.0, 3.0, "lunge", "correction", 0, "recovered", np.nan, 0.1),  # survives, never stable in the run
    (0.0, 3.0, "lunge", "deviation", 0, "fell", np.nan, 0.2),
]


def test_counts_follow_the_definitions(tmp_path):
    d = _summary(tmp_path, ROWS)
    md = write_report(d).read_text()
    assert (d / "claim.png").is_file()
    assert "| lunge lunge_trigger=correction | 2 | 1 | 0 | 1 | 1 | 0 |" in md
    assert "| lunge lunge_trigger=deviation | 2 | 1 | 1 | 2 | 0 | 0 |" in md
    assert "| 0 | 3.00 | fell | - / 100.0 | fell |" in md


def test_seeds_pool_into_medians_and_partial_survival_is_not_both(tmp_path):
    rows = [r for r in ROWS if r[1] == 2.0] + [
        (0.0, 2.0, "none", "correction", 1, "recovered", 4.0, 0.080),
        (0.0, 2.0, "lunge", "correction", 1, "fell", np.nan, 0.3),
        (0.0, 2.0, "lunge", "deviation", 1, "recovered", 1.0, 0.060),
    ]
    md = write_report(_summary(tmp_path, rows)).read_text()
    assert "| lunge lunge_trigger=correction | 0 | 0 | 0 | 0 | 0 | 1 |" in md
    assert "2 / 74.0 (1/2)" in md
    from walker.experiments.lunge_claim import cell_table, variant_labels

    df = pd.read_parquet(tmp_path / "summary.parquet")
    df["variant"] = variant_labels(df)
    c = count_claim(cell_table(df), "lunge lunge_trigger=deviation")
    assert (c.both_survive, c.fewer_steps_smaller_integral, c.next_step, c.cells) == (1, 1, 1, [(0.0, 2.0)])


def test_a_sweep_without_the_baseline_is_rejected(tmp_path):
    d = _summary(tmp_path, [r for r in ROWS if r[2] != "none"])
    with pytest.raises(ConfigError, match="needs the variant 'none'"):
        write_report(d)
