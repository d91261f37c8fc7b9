"""Running a sweep: a supervised local process pool, or an existing Dask cluster.

The runner never starts a cluster behind the user's back: ``scheduler="tcp://host:port"`` connects a
``distributed.Client`` to a running scheduler, waits at most ``scheduler_timeout`` seconds for a worker, and uses its
``concurrent.futures`` executor. Locally it uses :class:`walker.sweep.pool.WorkerPool`, whose workers die with the
sweep's process and whose dead worker costs only its own run.

Results are recorded as they arrive (see :mod:`walker.sweep.store`), and ``summary.parquet`` is written as soon as
the first run has finished, then every few seconds. A run that raises is recorded with status ``error`` and its
message, and never stops the sweep; a run whose worker died is run once more on a fresh worker and, if that worker
dies too, recorded as ``error`` ("worker died: killed by signal 9 (SIGKILL)"). Ctrl-C stops the workers, keeps
every finished run and re-raises. The spec is expanded lazily and checked on the distinct values of each axis
(:meth:`walker.sweep.spec.SweepSpec.validation_points`), so a sweep of a million runs starts within seconds.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import re
import sys
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from walker.errors import ConfigError, OutputError, check_range
from walker.outputs import jsonable
from walker.provenance import provenance
from walker.sweep.pool import TaskFailed, WorkerDied, WorkerPool
from walker.sweep.progress import DEFAULT_INTERVAL_S, Progress
from walker.sweep.spec import Identity, RunSpec, SweepSpec
from walker.sweep.store import FORMAT, ResultStore
from walker.sweep.targets import STATUSES, check_parameters, resolve_target, resolved_base, target_version

SUMMARY_EVERY_S = 2.0  # rebuild summary.parquet at most this often while running (and always at the end)
RETRIES = 1  # a run whose worker died is tried this many more times before it is recorded as an error
DEFAULT_SCHEDULER_TIMEOUT_S = 60.0
_ADDRESS = re.compile(r"^((tcp|tls|inproc|ucx|ws|wss)://[^\s/]+|[A-Za-z0-9_.\-\[\]:]+:\d+)$")


def _scalar(value: Any) -> Any:
    try:
        out = jsonable(value)
    except TypeError:
        return str(value)
    return out if out is None or isinstance(out, bool | int | float | str) else str(value)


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
            row[key] = _scalar(value)
    except Exception as exc:  # a failing run is a result, not a crash of the sweep
        row["status"] = "error"
        row["message"] = f"{type(exc).__name__}: {exc}"
        row["traceback"] = traceback.format_exc(limit=8)
    _stamp(row)
    row["wall_s"] = time.perf_counter() - t0
    row["worker"] = os.getpid()
    return row


def _stamp(row: dict[str, Any]) -> None:
    prov = provenance()
    row["git_commit"] = prov["git_commit"]
    row["walker_version"] = prov["versions"].get("walker", "")


def error_row(run: RunSpec, message: str) -> dict[str, Any]:
    """The record of a run that produced no row of its own (its worker died, or the executor failed it)."""
    row: dict[str, Any] = {"run_id": run.run_id, "index": run.index, "seed": run.seed, **run.params}
    row.update(status="error", message=message)
    _stamp(row)
    return row


@dataclass
class SweepOutcome:
    total: int
    skipped: int  # finished in an earlier invocation (resume)
    ran: int
    statuses: dict[str, int]
    summary_path: Path
    wall_s: float
    errors: int = 0  # runs of the spec whose record says "error"
    worker_deaths: int = 0  # workers that died holding a run (each run is retried once)
    set_aside: int = 0  # finished runs in the folder that are not part of this spec


class _LocalBackend:
    def __init__(self, n: int) -> None:
        self.pool = WorkerPool(n)
        self.capacity = n

    def submit(self, key: str, fn: Callable[..., Any], *args: Any) -> None:
        self.pool.submit(key, fn, *args)

    def wait(self, timeout: float) -> list[tuple[str, Any]]:
        return self.pool.wait(timeout)

    def shutdown(self, kill: bool) -> None:
        self.pool.shutdown(kill=kill)


class _ExecutorBackend:
    """Any ``concurrent.futures`` executor (Dask's); ``workers_alive`` tells when its cluster has none left."""

    def __init__(self, executor: cf.Executor, capacity: int, workers_alive: Callable[[], int], timeout: float) -> None:
        self.executor, self.capacity, self.workers_alive, self.timeout = executor, capacity, workers_alive, timeout
        self.futures: dict[cf.Future[Any], str] = {}
        self._no_worker_since: float | None = None
        self._checked = 0.0

    def submit(self, key: str, fn: Callable[..., Any], *args: Any) -> None:
        self.futures[self.executor.submit(fn, *args)] = key

    def wait(self, timeout: float) -> list[tuple[str, Any]]:
        done, _ = cf.wait(list(self.futures), timeout=timeout, return_when=cf.FIRST_COMPLETED)
        out: list[tuple[str, Any]] = []
        for fut in done:
            key = self.futures.pop(fut)
            try:
                out.append((key, fut.result()))
            except Exception as exc:  # e.g. Dask's KilledWorker: the run's workers kept dying
                died = type(exc).__name__ == "KilledWorker"
                text = f"{type(exc).__name__}: {exc}"
                out.append((key, TaskFailed(f"worker died ({text})" if died else text)))
        self._check_workers()
        return out

    def _check_workers(self) -> None:
        now = time.monotonic()
        if now - self._checked < 2.0:
            return
        self._checked = now
        if self.workers_alive() > 0:
            self._no_worker_since = None
        elif self._no_worker_since is None:
            self._no_worker_since = now
        elif now - self._no_worker_since > self.timeout:
            raise ConfigError(
                f"every Dask worker left the cluster and none joined within {self.timeout:g} s "
                "(--scheduler-timeout); finished runs are kept, continue with --resume"
            )

    def shutdown(self, kill: bool) -> None:
        for fut in self.futures:
            fut.cancel()


def check_scheduler_address(address: str) -> str:
    if not _ADDRESS.match(address):
        raise ConfigError(
            f"--scheduler {address!r} is not a Dask scheduler address; expected tcp://HOST:PORT (or HOST:PORT)"
        )
    return address


@contextmanager
def _backend(workers: int | None, scheduler: str | None, timeout: float) -> Iterator[Any]:
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise ConfigError("--scheduler needs dask.distributed: pip install 'walker[cluster]'") from None
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise ConfigError(
                f"cannot connect to the Dask scheduler at {scheduler} within {timeout:g} s: {exc}"
            ) from None
        try:
            try:
                client.wait_for_workers(1, timeout=timeout)
            except (OSError, TimeoutError) as exc:
                raise ConfigError(
                    f"no Dask worker joined the scheduler at {scheduler} within {timeout:g} s (--scheduler-timeout; "
                    f"{type(exc).__name__}); start workers with `dask worker {scheduler}`"
                ) from None
            threads = sum(client.nthreads().values()) or 1
            backend = _ExecutorBackend(
                client.get_executor(), 2 * threads + 4, lambda: len(client.scheduler_info()["workers"]), timeout
            )
            ok = False
            try:
                yield backend
                ok = True
            finally:
                backend.shutdown(kill=not ok)
        finally:
            client.close()  # disconnect only: the cluster belongs to the user
    else:
        n = workers or os.cpu_count() or 1
        local = _LocalBackend(n)
        ok = False
        try:
            yield local
            ok = True
        finally:
            local.shutdown(kill=not ok)


def _warn_stderr(text: str) -> None:
    print(f"walker sweep: warning: {text}", file=sys.stderr, flush=True)


class _Summary:
    """Writes summary.parquet after the first result, then at most every SUMMARY_EVERY_S (or ten times as long
    as the last write took, for very large sweeps), and at the end."""

    def __init__(self, store: ResultStore, rows: dict[str, dict[str, Any]]) -> None:
        self.store, self.rows = store, rows
        self.written_at: float | None = None
        self.gap = SUMMARY_EVERY_S

    def maybe(self) -> None:
        if self.written_at is None or time.monotonic() - self.written_at > self.gap:
            self.write()

    def write(self) -> None:
        t0 = time.monotonic()
        self.store.write_summary(self.rows.values())
        self.written_at = time.monotonic()
        self.gap = max(SUMMARY_EVERY_S, 10 * (self.written_at - t0))


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    scheduler_timeout: float = DEFAULT_SCHEDULER_TIMEOUT_S,
    resume: bool = False,
    allow_spec_change: bool = False,
    progress: bool = True,
    progress_interval: float = DEFAULT_INTERVAL_S,
    on_result: Callable[[dict[str, Any]], None] | None = None,
    warn: Callable[[str], None] | None = None,
) -> SweepOutcome:
    """Run every not-yet-finished run of ``spec``, recording results in ``out_dir`` (module docstring)."""
    t0 = time.perf_counter()
    warn = warn or _warn_stderr
    if not str(out_dir).strip():
        raise OutputError("--out is empty; give the sweep folder, e.g. --out results/sweeps/NAME")
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise ConfigError(f"--workers = {workers}; valid range is [1, inf)")
    check_range("--scheduler-timeout", scheduler_timeout, 0.0, 86400.0, lo_open=True, unit="s")
    check_range("--progress-interval", progress_interval, 0.0, 86400.0, unit="s")
    if scheduler:
        check_scheduler_address(scheduler)
    target = resolve_target(spec.target)
    check_parameters(target, spec.scenario, spec.parameters())
    for point in spec.validation_points():  # bad values fail here, before anything runs
        target.validate(spec.scenario, dict(point))
    base = resolved_base(target, spec.scenario)
    identity = Identity(spec.target, spec.scenario, base, target_version(target))
    total = spec.count()
    varied = [n for n in spec.varied if n != "seed"]
    meta = {
        "format": FORMAT,
        "spec": spec.to_table(),
        "target": spec.target,
        "scenario": spec.scenario,
        "version": identity.version,
        "base": base,
        "fixed": {k: v for k, v in {**base, **spec.fixed}.items() if k not in varied},
        "varied": varied,
        "runs": total,
    }
    store = ResultStore(out_dir)
    store.open()
    rows: dict[str, dict[str, Any]] = {}
    bar: Progress | None = None
    ran = deaths = set_aside = 0
    done: set[str] = set()
    failing = True
    try:
        store.check_resume(meta, resume=resume, allow_spec_change=allow_spec_change, warn=warn)
        done, set_aside = _reuse(store, spec, identity, rows, warn) if resume else (set(), 0)
        if spec.logs:
            store.logs_dir.mkdir(exist_ok=True)
        bar = Progress(
            total, done_before=len(done), label=f"sweep {spec.name}", interval=progress_interval, enabled=progress
        )
        summary = _Summary(store, rows)
        import pandas  # noqa: F401  (now, not at the first summary: results would wait for the import)
        import pyarrow.parquet  # noqa: F401

        with _backend(workers, scheduler, scheduler_timeout) as backend:
            pending = (r for r in spec.iter_runs(identity) if r.run_id not in done)
            attempts: dict[str, int] = {}
            inflight: dict[str, RunSpec] = {}

            def submit(run: RunSpec) -> None:
                attempts[run.run_id] = attempts.get(run.run_id, 0) + 1
                inflight[run.run_id] = run
                log = str(store.logs_dir / f"{run.run_id}.parquet") if spec.logs else None
                backend.submit(run.run_id, execute_run, spec.target, spec.scenario, run, log)

            def fill() -> None:
                while len(inflight) < backend.capacity:
                    run = next(pending, None)
                    if run is None:
                        return
                    submit(run)

            fill()
            while inflight:
                finished: list[dict[str, Any]] = []
                for key, result in backend.wait(0.5):
                    run = inflight.pop(key)
                    if isinstance(result, WorkerDied):
                        deaths += 1
                        if attempts[key] <= RETRIES:
                            warn(f"a worker (pid {result.pid}) died in run {run.index}: {result}; running it again")
                            submit(run)
                            continue
                        row = error_row(run, f"worker died: {result}, on each of {attempts[key]} tries")
                    elif isinstance(result, TaskFailed):
                        row = error_row(run, str(result))
                    else:
                        row = dict(result)
                    row["attempts"] = attempts[key]
                    finished.append(row)
                fill()  # the workers get their next runs before the records and the summary are written
                for row in finished:
                    stored = store.record(row)
                    rows[stored["run_id"]] = stored
                    ran += 1
                    bar.update(stored["status"])
                    if on_result is not None:
                        on_result(stored)
                if finished:
                    summary.maybe()
                bar.tick()
        failing = False
    finally:
        if bar is not None:
            bar.close()
        try:
            if rows:
                store.write_summary(rows.values())
        except OutputError as exc:
            if not failing:
                raise
            warn(f"the summary could not be rewritten ({exc}); `walker report` rebuilds it from the run records")
        finally:
            store.close()
    statuses: dict[str, int] = {}
    for row in rows.values():
        statuses[row["status"]] = statuses.get(row["status"], 0) + 1
    return SweepOutcome(
        total=total,
        skipped=len(done),
        ran=ran,
        statuses=statuses,
        summary_path=store.summary_path,
        wall_s=time.perf_counter() - t0,
        errors=statuses.get("error", 0),
        worker_deaths=deaths,
        set_aside=set_aside,
    )


def _reuse(
    store: ResultStore,
    spec: SweepSpec,
    identity: Identity,
    rows: dict[str, dict[str, Any]],
    warn: Callable[[str], None],
) -> tuple[set[str], int]:
    """Load the folder's records into ``rows`` (those of this spec, re-indexed to it); returns the ids of the
    finished runs to skip and how many records belong to no run of this spec (kept aside). Runs recorded as
    errors are run again."""
    records = store.load_records(warn)
    if not records:
        return set(), 0
    done: set[str] = set()
    aside = errors = 0
    for rid, row in records.items():
        index = spec.locate(row, row.get("seed"), identity, rid)
        if index is None:
            aside += 1
            continue
        if row.get("status") == "error":
            errors += 1
            continue
        # a parameter an older spec left out ran at the base's value (locate checked it): the summary says so
        rows[rid] = {**row, **spec.parameters_of(row, identity), "index": index}
        done.add(rid)
    if aside:
        warn(
            f"{aside} finished run(s) in {store.runs_dir} are not part of this spec (other values or settings); "
            "they are kept there and left out of the summary"
        )
    if errors:
        warn(f"{errors} run(s) recorded as errors are run again")
    commit = provenance()["git_commit"]
    others = sorted({str(r.get("git_commit")) for r in rows.values()} - {commit})
    if others:
        warn(
            f"{len(done)} reused run(s) were made at commit(s) {', '.join(others)}, this is {commit}: runs are matched "
            "by parameters, seed and walker version, not by commit; use a fresh --out if the code change matters"
        )
    return done, aside
