"""``walker sweep SPEC --out DIR [--workers N | --scheduler tcp://HOST:PORT] [--resume]``."""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a batch sweep from a TOML spec",
        description="Run every run of a sweep spec; results go to DIR/summary.parquet "
        "(one row per run) and DIR/runs/ (one record per finished run).",
    )
    p.add_argument("spec", help="sweep spec (TOML), e.g. experiments/sweeps/smoke.toml")
    p.add_argument("--out", required=True, help="sweep folder")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: number of cores)")
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--resume", action="store_true", help="skip the runs already finished in --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from walker.errors import ConfigError
    from walker.sweep import load_spec, run_sweep

    if args.workers is not None and args.scheduler:
        raise ConfigError("--workers and --scheduler exclude each other: the cluster decides its workers")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers = {args.workers}; valid range is [1, inf)")
    spec = load_spec(args.spec)
    try:
        outcome = run_sweep(
            spec,
            args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=not args.no_progress,
        )
    except KeyboardInterrupt:
        print(
            f"walker sweep: interrupted; finished runs are kept in {args.out}, continue with --resume", file=sys.stderr
        )
        return 130
    counts = ", ".join(f"{k} {v}" for k, v in sorted(outcome.statuses.items()))
    print(
        f"sweep {spec.name}: {outcome.total} runs ({outcome.skipped} already done, {outcome.ran} ran) in "
        f"{outcome.wall_s:.1f} s; {counts}; summary: {outcome.summary_path}"
    )
    return 0
