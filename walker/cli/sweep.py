"""``walker sweep SPEC --out DIR [--robot NAME|PATH] [--workers N | --scheduler tcp://HOST:PORT] [--resume]``.

Exit code 0 when every run has a result (recovered, fell, diverged), 1 when some ended in an error (the last line
says how many; ``--resume`` runs them again), 2 on bad input or an I/O error, 130 on Ctrl-C (finished runs kept).
"""

from __future__ import annotations

import argparse
import sys


def _seconds(text: str) -> float:
    import math

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number of seconds >= 0")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    from walker.sweep.progress import DEFAULT_INTERVAL_S
    from walker.sweep.runner import DEFAULT_SCHEDULER_TIMEOUT_S

    p = sub.add_parser(
        "sweep",
        help="run a batch sweep from a TOML spec",
        description="Run every run of a sweep spec; results go to DIR/summary.parquet "
        "(one row per run) and DIR/runs/ (one record per finished run). See docs/sweeps.md.",
    )
    p.add_argument("spec", help="sweep spec (TOML), e.g. experiments/sweeps/smoke.toml")
    p.add_argument("--out", required=True, help="sweep folder")
    p.add_argument(
        "--robot",
        default=None,
        metavar="NAME|PATH",
        help="run every point on this robot (the spec's [fixed] sim.model; a spec may vary sim.model instead)",
    )
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: number of cores)")
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument(
        "--scheduler-timeout",
        type=_seconds,
        default=DEFAULT_SCHEDULER_TIMEOUT_S,
        help="give up when no Dask worker has joined within this many seconds (default: %(default)g)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="reuse the finished runs in --out (matched by parameters and seed) and run only the others",
    )
    p.add_argument(
        "--allow-spec-change",
        action="store_true",
        help="with --resume: accept changed fixed parameters; the older runs stay in DIR/runs, out of the summary",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar or progress lines")
    p.add_argument(
        "--progress-interval",
        type=_seconds,
        default=DEFAULT_INTERVAL_S,
        help="seconds between progress lines when stderr is not a terminal (default: %(default)g)",
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from walker.errors import ConfigError
    from walker.sweep import load_spec, run_sweep

    if args.workers is not None and args.scheduler:
        raise ConfigError("--workers and --scheduler exclude each other: the cluster decides its workers")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers = {args.workers}; valid range is [1, inf)")
    spec = load_spec(args.spec)
    if args.robot is not None:
        spec = with_robot(spec, args.robot)
    try:
        outcome = run_sweep(
            spec,
            args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            scheduler_timeout=args.scheduler_timeout,
            resume=args.resume,
            allow_spec_change=args.allow_spec_change,
            progress=not args.no_progress,
            progress_interval=args.progress_interval,
        )
    except KeyboardInterrupt:
        print(f"walker sweep: stopped; finished runs are kept in {args.out}, continue with --resume", file=sys.stderr)
        raise
    counts = ", ".join(f"{k} {v}" for k, v in sorted(outcome.statuses.items()))
    print(
        f"sweep {spec.name}: {outcome.total} runs ({outcome.skipped} already done, {outcome.ran} ran) in "
        f"{outcome.wall_s:.1f} s; {counts}; summary: {outcome.summary_path}"
    )
    if outcome.errors:
        died = f", {outcome.worker_deaths} worker death(s)" if outcome.worker_deaths else ""
        print(
            f"walker sweep: {outcome.errors} of {outcome.total} runs ended in an error{died}; their messages are in "
            f"the summary's message column; --resume runs them again",
            file=sys.stderr,
        )
        return 1
    return 0


def with_robot(spec, robot: str):
    """``spec`` with ``sim.model = robot`` in its ``[fixed]`` table; refused when the spec sets the robot itself."""
    import dataclasses

    from walker.errors import ConfigError

    if "sim.model" in spec.parameters():
        raise ConfigError(f"--robot {robot}: the spec {spec.name!r} sets sim.model itself; give one or the other")
    return dataclasses.replace(spec, fixed={**spec.fixed, "sim.model": robot})
