"""Resume by run identity: an extended grid or more seeds run only the new runs, a changed fixed setting is refused
by name, corrupt records are re-run; a spec of a million runs starts without expanding or validating every run."""

from __future__ import annotations

import pandas as pd
import pytest

from tests.sweep import faults
from walker.errors import ConfigError
from walker.outputs import loads
from walker.sweep import ResultStore, read_summary, run_sweep, spec_from_table


def _table(journal, impulses=(0.2, 0.6), seeds=(0,), **tables):
    table = {
        "sweep": {"name": "grow", "target": "synthetic", "scenario": "oscillator", "seeds": list(seeds)},
        "fixed": {"work": 200, "journal": str(journal)},
        "grid": {"impulse": list(impulses)},
    }
    for key, value in tables.items():
        table.setdefault(key, {}).update(value)
    return table


def _sweep(table, out, warnings=None, **kw):
    return run_sweep(
        spec_from_table(table),
        out,
        workers=2,
        progress=False,
        warn=([] if warnings is None else warnings).append,
        **{"resume": True, **kw},
    )


def test_an_extended_grid_and_new_seeds_run_only_the_new_runs(tmp_path):
    log, out = tmp_path / "journal.jsonl", tmp_path / "out"
    first = _sweep(_table(log), out, resume=False)
    assert (first.total, first.ran) == (2, 2)
    records = {p.name: p.read_bytes() for p in ResultStore(out).runs_dir.glob("*.json")}
    # one more impulse, one more seed, a new description, and a fixed value that restates the target's default
    grown = _table(log, impulses=(0.2, 0.6, 1.2), seeds=(0, 1), fixed={"omega": 6.0})
    grown["sweep"]["description"] = "now with a third impulse and a second seed"
    again = _sweep(grown, out)
    assert (again.total, again.skipped, again.ran) == (6, 2, 4)
    runs = faults.ends(faults.journal(log))
    assert len(runs) == 6 and set(runs.values()) == {1}  # every run ran exactly once over both invocations
    assert {p.name: p.read_bytes() for p in ResultStore(out).runs_dir.glob("*.json") if p.name in records} == records
    df = read_summary(out)
    assert len(df) == 6 and list(df["index"]) == list(range(6)) and df["run_id"].is_unique
    # the same spec again: nothing to run
    assert _sweep(grown, out).ran == 0
    # a fixed parameter moved into the grid keeps the identities of its old value's runs
    moved = _table(log, impulses=(0.2, 0.6, 1.2), seeds=(0, 1), grid={"omega": [6.0, 8.0]})
    outcome = _sweep(moved, out)
    assert (outcome.total, outcome.skipped, outcome.ran) == (12, 6, 6)
    assert set(faults.ends(faults.journal(log)).values()) == {1} and len(faults.ends(faults.journal(log))) == 12
    # the reused runs' records never named omega: the summary gives them the value they ran at, not a gap
    df = read_summary(out)
    assert df["omega"].notna().all() and sorted(df["omega"].value_counts().items()) == [(6.0, 6), (8.0, 6)]


def test_a_resumed_sweep_equals_one_run_in_one_go(tmp_path):
    log = tmp_path / "journal.jsonl"
    _sweep(_table(log, impulses=(0.2,)), tmp_path / "grown", resume=False)
    _sweep(_table(log, impulses=(0.2, 0.6, 1.2), seeds=(0, 1)), tmp_path / "grown")
    _sweep(_table(log, impulses=(0.2, 0.6, 1.2), seeds=(0, 1)), tmp_path / "once", resume=False)
    pd.testing.assert_frame_equal(read_summary(tmp_path / "grown"), read_summary(tmp_path / "once"), check_exact=True)


def test_a_changed_fixed_setting_is_refused_by_name_unless_allowed(tmp_path):
    log, out = tmp_path / "journal.jsonl", tmp_path / "out"
    _sweep(_table(log), out, resume=False)
    changed = _table(log, fixed={"work": 300, "damping": 0.3})
    names = r"other fixed settings: damping = 0.2 then, 0.3 now; work = 200 then, 300 now"
    with pytest.raises(ConfigError, match=names):
        _sweep(changed, out)
    with pytest.raises(ConfigError, match=r"\[sweep\].scenario = 'oscillator' then, 'other' now"):
        _sweep({**changed, "sweep": {**changed["sweep"], "scenario": "other"}}, out)
    warnings: list[str] = []
    outcome = _sweep(changed, out, warnings, allow_spec_change=True)
    assert (outcome.skipped, outcome.ran, outcome.set_aside) == (0, 2, 2)
    assert any("the fixed settings changed (damping" in w for w in warnings)
    assert any("2 finished run(s)" in w and "not part of this spec" in w for w in warnings)
    assert len(read_summary(out)) == 2 and set(read_summary(out)["work"]) == {300}
    assert len(ResultStore(out).record_names()) == 4  # the older runs are kept, out of the summary


def test_without_resume_a_folder_with_runs_is_refused(tmp_path):
    log, out = tmp_path / "journal.jsonl", tmp_path / "out"
    _sweep(_table(log), out, resume=False)
    with pytest.raises(ConfigError, match="already holds 2 finished run.*--resume"):
        _sweep(_table(log), out, resume=False)


def test_a_corrupt_run_record_is_warned_of_and_run_again(tmp_path):
    log, out = tmp_path / "journal.jsonl", tmp_path / "out"
    _sweep(_table(log, impulses=(0.2, 0.6, 1.0)), out, resume=False)
    store = ResultStore(out)
    truncated, empty, nan = store.record_names()
    truncated.write_bytes(truncated.read_bytes()[:20])
    empty.write_bytes(b"")
    nan.write_text(nan.read_text().replace('"peak_m": ', '"peak_m": NaN, "x": '))  # not strict JSON
    warnings: list[str] = []
    outcome = _sweep(_table(log, impulses=(0.2, 0.6, 1.0)), out, warnings)
    assert (outcome.skipped, outcome.ran) == (0, 3)
    for path in (truncated, empty, nan):
        assert any(f"run record {path} is corrupt" in w and "run again" in w for w in warnings), warnings
        assert path.with_name(path.name + ".corrupt").is_file() and loads(path.read_bytes())["status"]
    assert len(read_summary(out)) == 3


def test_a_million_run_spec_starts_at_once_validating_each_axis_value_not_each_run(tmp_path, monkeypatch):
    from walker.sweep.synthetic import TARGET

    calls = []
    real = TARGET.validate
    monkeypatch.setattr(TARGET, "validate", lambda scenario, params: (calls.append(params), real(scenario, params)))
    axis = [round(0.01 * i, 2) for i in range(1, 101)]
    table = {
        "sweep": {"name": "huge", "target": "synthetic", "scenario": "oscillator", "seeds": [0]},
        "fixed": {"work": 10},
        "grid": {"impulse": axis, "damping": [round(0.001 * i, 3) for i in range(1, 101)], "omega": axis},
    }
    spec = spec_from_table(table)
    assert spec.count() == 1_000_000

    class Enough(Exception):
        pass

    def stop_after_three(row):
        if len(ResultStore(tmp_path / "huge").record_names()) >= 3:
            raise Enough

    with pytest.raises(Enough):
        run_sweep(spec, tmp_path / "huge", workers=2, progress=False, on_result=stop_after_three)
    assert len(calls) == 1 + 3 * 100 + 1  # the fixed values, each axis value, the first run
    first = len(ResultStore(tmp_path / "huge").record_names())
    assert 3 <= len(read_summary(tmp_path / "huge")) <= first <= 4
    assert loads((tmp_path / "huge" / "sweep.json").read_text())["runs"] == 1_000_000
    # a resume matches its records by looking each one up in the spec, not by a pass over a million runs
    spec_again = spec_from_table(table)
    located = []
    real_locate = type(spec_again).locate
    monkeypatch.setattr(type(spec_again), "locate", lambda *a: located.append(a[4]) or real_locate(*a))

    def stop_after_six(row):
        if len(ResultStore(tmp_path / "huge").record_names()) >= first + 3:
            raise Enough

    with pytest.raises(Enough):
        run_sweep(spec_again, tmp_path / "huge", workers=2, progress=False, on_result=stop_after_six, resume=True)
    assert len(located) == first
    df = read_summary(tmp_path / "huge")
    assert df["run_id"].is_unique and df["index"].is_monotonic_increasing and len(df) >= first + 3
