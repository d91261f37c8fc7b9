"""Running a sweep on the ``concurrent.futures`` interface: a local process pool, or an existing Dask cluster.

The runner never starts a cluster behind the user's back: ``scheduler="tcp://host:port"`` connects a
``distributed.Client`` to a running scheduler and uses its executor. Results are recorded as they arrive (see
:mod:`walker.sweep.store`); a run that raises is recorded with status ``error`` and its message, and never stops
the sweep. Ctrl-C cancels the pending runs, keeps every finished one and re-raises.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from walker.errors import ConfigError
from walker.provenance import provenance
from walker.sweep.spec import RunSpec, SweepSpec
from walker.sweep.store import ResultStore
from walker.sweep.targets import STATUSES, check_parameters, resolve_target

SUMMARY_EVERY_S = 2.0  # rebuild summary.parquet at most this often while running (and always at the end)


def execute_run(target_ref: str, scenario: str, run: RunSpec, log_path: str | None) -> dict[str, Any]:
    """Run one sweep point in a worker; always returns a row, never raises."""
    t0 = time.perf_counter()
    row: dict[str, Any] = {"run_id": run.run_id, "index": run.index, "seed": run.seed, **run.params}
    try:
        target = resolve_target(target_ref)
        out = target.run(scenario, dict(run.params), run.seed, Path(log_path) if log_path else None)
        status = out.get("status")
        if status not in STATUSES:
            raise ConfigError(f"target returned status {status!r}; valid statuses: {', '.join(STATUSES)}")
        row["status"] = status
        row["message"] = str(out.get("message", ""))
        for key, value in out.get("metrics", {}).items():
            row[key] = value
    except Exception as exc:  # a failing run is a result, not a crash of the sweep
        row["status"] = "error"
        row["message"] = f"{type(exc).__name__}: {exc}"
        row["traceback"] = traceback.format_exc(limit=8)
    prov = provenance()
    row["git_commit"] = prov["git_commit"]
    row["walker_version"] = prov["versions"].get("walker", "")
    row["wall_s"] = time.perf_counter() - t0
    row["worker"] = os.getpid()
    return row


@dataclass
class SweepOutcome:
    total: int
    skipped: int  # finished in an earlier invocation (resume)
    ran: int
    statuses: dict[str, int]
    summary_path: Path
    wall_s: float


@contextmanager
def _executor(workers: int | None, scheduler: str | None) -> Iterator[cf.Executor]:
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise ConfigError("--scheduler needs dask.distributed: pip install 'walker[cluster]'") from None
        try:
            client = Client(scheduler, timeout=10)
        except OSError as exc:
            raise ConfigError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from None
        try:
            yield client.get_executor()
        finally:
            client.close()  # disconnect only: the cluster belongs to the user
    else:
        n = workers or os.cpu_count() or 1
        if n < 1:
            raise ConfigError(f"--workers = {workers}; valid range is [1, inf)")
        pool = cf.ProcessPoolExecutor(max_workers=n)
        try:
            yield pool
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    on_result: Callable[[dict[str, Any]], None] | None = None,
) -> SweepOutcome:
    """Run every not-yet-finished run of ``spec``, recording results in ``out_dir``."""
    t0 = time.perf_counter()
    target = resolve_target(spec.target)
    check_parameters(target, spec.scenario, spec.parameters())
    runs = spec.runs()
    for run in runs:  # bad values fail here, before anything runs
        target.validate(spec.scenario, dict(run.params))
    store = ResultStore(out_dir)
    store.prepare(spec.to_table(), spec.fingerprint(), resume=resume)
    done = store.finished_ids()
    todo = [r for r in runs if r.run_id not in done]
    if spec.logs:
        store.logs_dir.mkdir(exist_ok=True)
    bar = _progress_bar(len(runs), len(runs) - len(todo), spec.name) if progress else None
    ran = 0
    last_summary = time.perf_counter()
    try:
        with _executor(workers, scheduler) as pool:
            futures = {
                pool.submit(
                    execute_run,
                    spec.target,
                    spec.scenario,
                    run,
                    str(store.logs_dir / f"{run.run_id}.parquet") if spec.logs else None,
                ): run
                for run in todo
            }
            for fut in cf.as_completed(futures):
                row = fut.result()
                store.record(row)
                ran += 1
                if on_result is not None:
                    on_result(row)
                if bar is not None:
                    bar.update(1)
                if time.perf_counter() - last_summary > SUMMARY_EVERY_S:
                    store.write_summary()
                    last_summary = time.perf_counter()
    finally:
        if bar is not None:
            bar.close()
        if store.finished_ids():
            store.write_summary()
    statuses: dict[str, int] = {}
    for row in store.rows():
        statuses[row["status"]] = statuses.get(row["status"], 0) + 1
    return SweepOutcome(
        total=len(runs),
        skipped=len(runs) - len(todo),
        ran=ran,
        statuses=statuses,
        summary_path=store.summary_path,
        wall_s=time.perf_counter() - t0,
    )


def _progress_bar(total: int, initial: int, name: str) -> Any:
    import sys

    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=f"sweep {name}", unit="run", disable=not sys.stderr.isatty())
