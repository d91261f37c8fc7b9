"""The repository's shared pieces: error messages, footstep plans, logs, CLI."""

from __future__ import annotations

import numpy as np
import pytest

from walker.errors import ConfigError, check_choice, check_keys, check_range
from walker.gait import Footstep, FootstepPlan
from walker.logs import read_log, write_log


def test_check_range_names_field_value_and_range():
    with pytest.raises(ConfigError, match=r"dt = 0 s is out of range; valid range is \(0, inf\) s"):
        check_range("dt", 0, lo=0, lo_open=True, unit="s")
    with pytest.raises(ConfigError, match="dt must be a finite number"):
        check_range("dt", float("nan"), lo=0)
    with pytest.raises(ConfigError, match="dt must be a number, got 'x'"):
        check_range("dt", "x", lo=0)
    assert check_range("w", 0.5, 0, 1) == 0.5


def test_check_choice_and_keys_list_valid_options():
    with pytest.raises(ConfigError, match="valid choices: 'none', 'lunge'"):
        check_choice("balance", "foo", ["none", "lunge"])
    with pytest.raises(ConfigError, match="unknown key.*frce.*valid keys: duration, force"):
        check_keys("[push]", ["frce"], ["force", "duration"])


def _plan():
    return FootstepPlan.of(
        [
            Footstep("left", 0.0, 0.05, 0.0, 0.0, 1.0, 0.0),
            Footstep("right", 0.0, -0.05, 0.0, 1.0, 2.0, 0.2),
            Footstep("left", 0.05, 0.05, 0.0, 2.0, 3.0, 0.2),
        ]
    )


def test_footstep_plan_lookup_and_shift():
    plan = _plan()
    assert plan.index_at(0.5) == 0 and plan.index_at(1.0) == 1 and plan.index_at(9.0) == 2
    moved = plan.shifted(1, 0.0, -0.02)
    assert moved[0].y == 0.05 and moved[1].y == pytest.approx(-0.07) and moved[2].y == pytest.approx(0.03)
    with pytest.raises(ConfigError, match="from_index = 5; valid range is"):
        plan.shifted(5, 0, 0)


def test_footstep_plan_rejects_gaps_and_bad_steps():
    with pytest.raises(ConfigError, match="footstep 1 begins at 1.5 s but footstep 0 ends at 1 s"):
        FootstepPlan.of([Footstep("left", 0, 0, 0, 0, 1), Footstep("right", 0, 0, 0, 1.5, 2)])
    with pytest.raises(ConfigError, match="side"):
        Footstep("middle", 0, 0, 0, 0, 1)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="Footstep.x must be finite"):
        Footstep("left", float("nan"), 0, 0, 0, 1)


def test_log_round_trip_is_bit_exact(tmp_path):
    rng = np.random.default_rng(1)
    cols = {"t": np.arange(10) * 0.01, "zmp_x": rng.normal(size=10)}
    path = write_log(tmp_path / "log.parquet", cols, {"seed": 1, "config": {"a": [1, 2]}})
    df, meta = read_log(path)
    assert meta == {"seed": 1, "config": {"a": [1, 2]}}
    assert np.array_equal(df["zmp_x"].to_numpy(), cols["zmp_x"])
    with pytest.raises(ConfigError, match="different lengths"):
        write_log(tmp_path / "bad.parquet", {"a": [1, 2], "b": [1]}, {})
