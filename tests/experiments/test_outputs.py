"""What the commands write: strict JSON everywhere, a run's outputs all or none, figures that show how each run ended
(status and end time, a visible push band, legends off the data, units, colour-blind-safe colours), progress
without a terminal, and the baselines command's output only where --out says."""

from __future__ import annotations

import errno
import io
import json
import os
from pathlib import Path

import matplotlib.colors as mcolors
import numpy as np
import pytest

from tests.experiments import fakes
from walker.cli.main import main
from walker.experiments.figures import OKABE_ITO, PUSH_MIN_WIDTH

ROOT = Path(__file__).resolve().parents[2]


def strict(text: str | bytes):
    """json.loads that refuses NaN and infinities (what a strict parser does)."""

    def refuse(name):
        raise ValueError(f"{name} in JSON")

    return json.loads(text, parse_constant=refuse)


@pytest.fixture
def no_mujoco(monkeypatch):
    """walk and push run on fake outcomes (fell_at: variant -> time of the fall)."""
    import walker.experiments.run

    falls: dict[str, float] = {}

    def fake(scenario, **kw):
        pushed = scenario.push.force > 0
        return fakes.outcome(scenario, fell_at=falls.get(scenario.balance.strategy), pushed=pushed)

    monkeypatch.setattr(walker.experiments.run, "run_scenario", fake)
    return falls


@pytest.fixture
def figures(monkeypatch):
    """The figures the commands make, kept open (path name -> matplotlib figure)."""
    import walker.experiments.figures as figs
    import walker.outputs as outputs

    kept: dict[str, object] = {}
    real = outputs.save_figure

    def keep(plt, fig, out, dpi=130):
        kept[Path(out).name] = fig
        fig.canvas.draw()
        return real(plt, plt.figure(), out, dpi)  # writes a (blank) file; the real figure stays open

    monkeypatch.setattr(figs, "save_figure", keep)
    monkeypatch.setattr(outputs, "save_figure", keep)
    yield kept
    import matplotlib.pyplot as plt

    plt.close("all")


def _legend_off_the_data(fig) -> None:
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert legends
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent(renderer)), "the legend covers an axes"


def _colour(c) -> str:
    return mcolors.to_hex(c).upper()


def test_walk_writes_strict_json_and_a_title_that_says_completed(tmp_path, no_mujoco, figures, capsys):
    out = tmp_path / "w"
    assert main(["walk", "--duration", "5", "--out", str(out)]) == 0
    assert "completed after 3.99 s" in capsys.readouterr().out  # an unpushed walk has nothing to recover from
    summary = strict((out / "summary.json").read_text())
    assert summary["status"] == "recovered" and summary["steps_to_stabilize"] is None and summary["ratio"] is None
    import pyarrow.parquet as pq

    meta = pq.read_schema(out / "log.parquet").metadata[b"walker"]
    assert strict(meta)["metrics"]["ratio"] is None  # the log's metadata too
    fig = figures["zmp.png"]
    assert "completed at 3.99 s" in fig.axes[0].get_title() and "recovered" not in fig.axes[0].get_title()
    _legend_off_the_data(fig)
    lines = {line.get_label(): line for line in fig.axes[1].get_lines()}
    measured, contact = lines["ZMP (measured)"], lines["ZMP (contact forces)"]
    assert {_colour(measured.get_color()), _colour(contact.get_color())} <= set(OKABE_ITO.values())
    assert measured.get_linestyle() != contact.get_linestyle()  # not told apart by hue alone
    assert fig.axes[1].get_xlabel() == "time t [s]" and all("[m]" in ax.get_ylabel() for ax in fig.axes)
    assert sorted(p.name for p in out.iterdir()) == ["log.parquet", "summary.json", "zmp.png"]


def test_push_figure_shows_status_end_time_and_a_visible_push_band(tmp_path, no_mujoco, figures, capsys):
    no_mujoco["none"] = 2.5  # the walker alone falls at 2.5 s
    out = tmp_path / "p"
    argv = ["push", "--scenario", "paper-push", "--duration", "5", "--at", "1.0", "--compare", "--out", str(out)]
    assert main(argv) == 0
    assert "none  : fell at 2.50 s" in capsys.readouterr().out
    summary = strict((out / "summary.json").read_text())
    assert summary["none"]["status"] == "fell" and summary["lunge"]["steps_to_stabilize"] is None
    fig = figures["fig4.png"]
    _legend_off_the_data(fig)
    labels = fig.legends[0].get_texts()
    texts = [t.get_text() for t in labels]
    assert "ZMP with lunge (recovered, ran to 3.99 s)" in texts and "ZMP without (fell at 2.50 s)" in texts
    ax = fig.axes[0]
    band = next(p for p in ax.patches if p.get_label().startswith("push"))
    width = band.get_window_extent().width / ax.get_window_extent().width
    assert width >= 0.01 and band.get_label() == "push 1.00-1.01 s"  # 0.01 s of 4, drawn over 1 % of the axes
    assert band.get_width() == pytest.approx(PUSH_MIN_WIDTH * 3.99)
    ends = [line for line in ax.get_lines() if line.get_linestyle() == ":"]
    assert [line.get_xdata()[0] for line in ends] == [2.5]  # the fall is marked where it happened
    assert all(_colour(line.get_color()) in OKABE_ITO.values() for line in ax.get_lines())
    assert ax.get_ylabel() == "ZMP lateral y [m]" and ax.get_xlabel() == "time t [s]"


def test_compare_table_and_figure_say_how_each_run_ended_and_out_may_be_a_folder(tmp_path, no_mujoco, capsys):
    no_mujoco["none"] = 2.17
    main(["push", "--scenario", "paper-push", "--duration", "5", "--at", "1.0", "--compare", "--out", str(tmp_path)])
    capsys.readouterr()
    logs = [str(tmp_path / "lunge.parquet"), str(tmp_path / "none.parquet")]
    folder = tmp_path / "figs"
    folder.mkdir()
    assert main(["compare", *logs, "--out", str(folder)]) == 0
    text = capsys.readouterr().out
    assert "| status | recovered | fell |" in text and "| end of run [s] | 3.99 | 2.17 |" in text
    assert f"wrote {folder / 'compare.png'}" in text and (folder / "compare.png").stat().st_size > 10_000
    assert not (tmp_path / "figs.png").exists()


def test_a_full_disk_while_writing_a_runs_outputs_leaves_the_older_outputs_untouched(tmp_path, no_mujoco, monkeypatch):
    import walker.outputs

    out = tmp_path / "w"
    assert main(["walk", "--duration", "5", "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real = walker.outputs._write_fully

    def full(path, fh, payload):
        if Path(path).name == "summary.json":  # the log and the figure were written, then the disk is full
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(path, fh, payload)

    monkeypatch.setattr(walker.outputs, "_write_fully", full)
    err = io.StringIO()
    monkeypatch.setattr("sys.stderr", err)
    assert main(["walk", "--duration", "5", "--seed", "3", "--out", str(out)]) == 2
    assert "No space left on device" in err.getvalue() and "summary.json" in err.getvalue()
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # none of the new run's files, no staging


def test_sweep_records_summary_description_are_strict_json(tmp_path):
    from walker.sweep import read_summary, run_sweep, spec_from_table

    spec = spec_from_table(
        {"sweep": {"name": "nan", "target": "tests.sweep.nan_target:TARGET", "scenario": "x"}, "grid": {"x": [1, 2]}}
    )
    run_sweep(spec, tmp_path / "s", workers=1, progress=False)
    for path in [tmp_path / "s" / "sweep.json", *(tmp_path / "s" / "runs").glob("*.json")]:
        strict(path.read_text())
    record = strict(next((tmp_path / "s" / "runs").glob("*.json")).read_text())
    assert record["nan"] is None and record["inf"] is None and record["minus_inf"] is None
    df = read_summary(tmp_path / "s")
    assert df["nan"].isna().all() and list(df["x2"]) == [2.0, 4.0]


def test_survival_map_axes_have_units_and_a_colour_blind_safe_map(tmp_path, figures):
    from walker.sweep import run_sweep, spec_from_table
    from walker.sweep.report import make_report

    spec = spec_from_table(
        {
            "sweep": {"name": "m", "target": "synthetic", "scenario": "x"},
            "fixed": {"work": 100},
            "grid": {"impulse": [0.2, 1.2], "direction": [0.0, 90.0]},
        }
    )
    run_sweep(spec, tmp_path / "s", workers=1, progress=False)
    make_report(tmp_path / "s", x="impulse_Ns", y="direction")
    fig = figures["survival_map.png"]
    ax = fig.axes[0]
    assert ax.get_xlabel() == "push impulse [N s]" and ax.get_ylabel() == "direction [deg]"
    assert ax.images[0].get_cmap().name == "cividis"
    assert fig.axes[-1].get_ylabel() == "fraction of runs recovered [-]"


def test_progress_without_a_terminal_is_lines_with_counts_statuses_and_eta():
    from walker.sweep.progress import Progress

    stream = io.StringIO()
    bar = Progress(4, done_before=1, label="sweep t", interval=0, stream=stream)
    bar.update("recovered")
    bar.tick()  # nothing new: no repeated line at interval 0
    bar.update("fell")
    bar.close()
    lines = stream.getvalue().splitlines()
    assert lines[0] == "sweep t: 4 runs, 1 already done, 3 to run"
    assert lines[1].startswith("sweep t: 2/4 runs (1 already done), recovered 1; ") and "ETA" in lines[1]
    assert lines[2].startswith("sweep t: 3/4 runs (1 already done), fell 1, recovered 1;")
    assert lines[3].endswith("elapsed") and len(lines) == 4
    quiet = io.StringIO()
    slow = Progress(2, interval=3600, stream=quiet)
    slow.update("recovered")
    slow.tick()
    assert len(quiet.getvalue().splitlines()) == 1  # the start line only, until an hour has passed


def test_baselines_writes_only_where_out_says_with_progress_and_keeps_finished_sections_on_ctrl_c(
    tmp_path, monkeypatch, capsys
):
    tracked = ROOT / "results" / "baselines.md"
    tracked_before = tracked.read_bytes()
    calls = []

    def fake_compare(name, base, directions, **kw):
        calls.append(base["gait.step_duration"])
        assert kw["label"] == f"baselines {base['gait.step_duration']:g} s steps"
        return [], 0.5, {}

    monkeypatch.setattr("walker.experiments.baselines.compare", fake_compare)
    monkeypatch.setattr("walker.experiments.baselines.markdown", lambda r, ref, s: f"table for {ref}\n")
    assert main(["baselines", "--step-duration", "1.0", "0.5", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "## 1 s steps" in out and "## 0.5 s steps" in out and "wrote" not in out
    assert tracked.read_bytes() == tracked_before  # no --out: no file, the tracked table is left alone
    target = tmp_path / "b.md"
    assert main(["baselines", "--step-duration", "1.0", "0.5", "--out", str(target)]) == 0
    assert target.read_text().count("table for 0.5") == 2 and f"wrote {target}" in capsys.readouterr().out

    def interrupted(name, base, directions, **kw):
        calls.append(base["gait.step_duration"])
        if len(calls) == 2:
            raise KeyboardInterrupt
        return [], 0.25, {}

    calls.clear()
    monkeypatch.setattr("walker.experiments.baselines.compare", interrupted)
    assert main(["baselines", "--step-duration", "1.0", "0.5", "--out", str(target)]) == 130
    err = capsys.readouterr().err
    assert f"stopped after 1 of 2 section(s); they are in {target}" in err and "walker baselines: interrupted" in err
    assert "Traceback" not in err and "## 1 s steps" in target.read_text() and "## 0.5 s" not in target.read_text()


def test_bisections_report_progress_and_keep_their_order(monkeypatch, capsys):
    import walker.experiments.bisect_push as bisect_push

    monkeypatch.setattr(bisect_push, "_job", fakes.bisection_job)
    done = []
    configs = [{"push.direction": d} for d in (30.0, 60.0, 90.0)]
    found = bisect_push.bisect_many("paper-push", configs, workers=2, on_done=lambda i, r: done.append(i))
    assert [r.largest_survived_Ns for r in found] == [0.3, 0.6, 0.9] and sorted(done) == [0, 1, 2]
    from walker.sweep.progress import Progress

    stream = io.StringIO()
    bar = Progress(3, label="baselines bisections", unit="bisections", interval=0, stream=stream)
    bisect_push.bisect_many("paper-push", configs, workers=2, on_done=lambda i, r: bar.update("done"), on_wait=bar.tick)
    bar.close()
    assert "baselines bisections: 3/3 bisections, done 3" in stream.getvalue()
    assert np.isfinite([r.smallest_failed_Ns for r in found]).all()
