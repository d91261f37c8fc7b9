"""``walker walk`` end to end (a short walk) and its input errors; the smoke sweep of the push target."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from walker.cli.main import main
from walker.sweep import read_summary

ROOT = Path(__file__).resolve().parents[2]


def test_walk_writes_log_summary_and_plot(tmp_path, capsys):
    out = tmp_path / "walk"
    assert main(["walk", "--speed-x", "0.05", "--step-duration", "1.0", "--duration", "5", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("fell", "diverged", "duration_s", "distance_m", "max_zmp_error_m", "steps"):
        assert key in summary
    assert summary["fell"] is False and summary["duration_s"] == pytest.approx(5.0, abs=0.011)
    assert summary["steps"] >= 2 and summary["distance_m"] > 0.02
    assert (out / "log.parquet").is_file() and (out / "zmp.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--speed-x", "0.4"], "WalkCommand.speed_x = 0.4 m/s is out of range"),
        (["--step-duration", "1.2"], "gait.step_duration = 1.2 s is longer than the preview horizon"),
        (["--set", "sim.model=nao_unknown"], "nao_unknown"),
        (["--set", "walker.frobnicate=1"], "unknown parameter(s): walker.frobnicate"),
    ],
)
def test_walk_bad_input_fails_before_the_run(tmp_path, capsys, args, message):
    code = main(["walk", "--duration", "5", "--out", str(tmp_path / "w"), *args])
    assert code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "w" / "summary.json").exists()


def test_smoke_sweep_runs_and_resume_adds_nothing(tmp_path, capsys):
    spec = str(ROOT / "experiments" / "sweeps" / "smoke.toml")
    out = tmp_path / "smoke"
    assert main(["sweep", spec, "--workers", "2", "--out", str(out), "--no-progress"]) == 0
    first = read_summary(out)
    assert len(first) == 4 and set(first["status"]) <= {"recovered", "fell"}
    assert main(["sweep", spec, "--workers", "2", "--out", str(out), "--resume", "--no-progress"]) == 0
    assert "(4 already done, 0 ran)" in capsys.readouterr().out
    assert read_summary(out).equals(first)
