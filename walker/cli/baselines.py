"""``walker baselines [--robot NAME|PATH] [--step-duration 1.0 0.5] [--phases 0.3 0.4 0.6] [--timing-runs 3]
[--out FILE.md]``: the balance strategies side by side on the MuJoCo walker (the work is in
:mod:`walker.experiments.baselines`).

Progress goes to stderr as the bisections and reference runs finish (a bar on a terminal, lines otherwise). The
Markdown goes to stdout and, with ``--out``, to that file only, rewritten (atomically) after each step duration's
section, so Ctrl-C keeps every finished section; without ``--out`` no file is written (the tracked
``results/baselines.md`` is rewritten only when asked for by name).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from typing import Any

DIRECTIONS = {"lateral (270 deg, toward the swing side)": 270.0, "sagittal (0 deg, forward)": 0.0}
# beside the four strategies: the walker alone, the capture point and the lunge with the walker's early weight
# transfer on an early touch-down (walker.early_transfer), so that the lunge has its peers on the same walker (the
# MPC plans its own transfer and rejects the option); and the lunge with its reference change as a ramp over the
# double support, and split 80 / 20 over two footsteps (paper section 3)
VARIANTS: dict[str, dict[str, Any]] = {
    "none (early transfer)": {"balance.strategy": "none", "walker.early_transfer": True},
    "capture_point (early transfer)": {"balance.strategy": "capture_point", "walker.early_transfer": True},
    "lunge (early transfer)": {"balance.strategy": "lunge", "walker.early_transfer": True},
    "lunge (ramp)": {"balance.strategy": "lunge", "balance.lunge.shape": "ramp"},
    "lunge (80 / 20 over two footsteps)": {"balance.strategy": "lunge", "balance.lunge.ratios": [0.8, 0.2]},
}


def add_options(ap: argparse.ArgumentParser) -> None:
    from walker.cli.scenario_args import add_robot_option

    add_robot_option(ap)
    ap.add_argument(
        "--step-duration", type=float, nargs="+", default=None, help="gait step durations [s] (default: the robot's)"
    )
    ap.add_argument("--workers", type=int, default=2, help="bisection worker processes (default: %(default)s)")
    ap.add_argument("--tolerance", type=float, default=0.1, help="bisection tolerance [N s]")
    ap.add_argument("--seed", type=int, default=0, help="scenario seed (sensor noise) of every run")
    ap.add_argument(
        "--timing-runs", type=int, default=3, help="runs of the reference push per strategy for the tick costs"
    )
    ap.add_argument(
        "--phases",
        type=float,
        nargs="+",
        default=[0.3, 0.4, 0.6],
        help="push phases (push.progress into the left single support) to bisect at; the table gives the medians",
    )
    ap.add_argument(
        "--out", default=None, help="Markdown file to write, e.g. results/baselines.md (default: stdout only)"
    )
    ap.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    ap.add_argument(
        "--progress-interval", type=float, default=5.0, help="seconds between progress lines without a terminal"
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "baselines",
        help="the balance strategies side by side (largest survived pushes, tick costs)",
        description=(__doc__ or "").split("\n\n")[0],
    )
    add_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace, command: str | None = None) -> int:
    from walker.errors import ConfigError, check_range, check_seed
    from walker.experiments.baselines import compare, markdown
    from walker.outputs import atomic_write, prepare_out_file
    from walker.provenance import provenance

    check_seed("--seed", args.seed)
    check_range("--progress-interval", args.progress_interval, 0.0, 86400.0, unit="s")
    if args.workers < 1:
        raise ConfigError(f"--workers = {args.workers}; valid range is [1, inf)")
    from walker.experiments.scenario import load_scenario
    from walker.robots.derive import impulse_scale

    out = prepare_out_file(args.out, suffixes=(".md",), default_name="baselines.md") if args.out else None
    cmd = command or "walker baselines " + shlex.join(sys.argv[2:])
    robot_params = {} if args.robot is None else {"sim.model": args.robot}
    scenario = load_scenario("paper-push").with_params(robot_params)
    scale = impulse_scale(scenario.robot().extras.geometry)
    name = scenario.robot().description.name
    parts = [
        "# Balance strategies side by side on the MuJoCo walker" + ("" if name == "nao_like" else f": {name}"),
        "",
        f"Made by `{cmd}` (commit {provenance().get('git_commit') or 'uncommitted'}).",
        "",
    ]
    steps = args.step_duration or [scenario.gait.step_duration]
    done = 0
    try:
        for step in steps:
            t0 = time.time()
            base: dict[str, Any] = {
                **robot_params,
                "duration": 8.0,
                "gait.step_duration": step,
                "push.duration": 0.01,
                "push.phase": "left_single",
                "push.progress": 0.4,
                "push.at": 2.0,
                **({"seed": args.seed} if args.seed else {}),  # the scenario's own seed is 0
            }
            results, ref, settings = compare(
                "paper-push",
                base,
                DIRECTIONS,
                variants=VARIANTS,
                workers=args.workers,
                tolerance=args.tolerance,
                hi=2.0 * scale,
                phases=tuple(args.phases),
                timing_runs=args.timing_runs,
                progress=not args.no_progress,
                progress_interval=args.progress_interval,
                label=f"baselines {step:g} s steps",
            )
            parts += [
                f"## {step:g} s steps",
                "",
                markdown(results, ref, settings),
                f"({time.time() - t0:.0f} s wall for this section)",
                "",
            ]
            done += 1
            print("\n".join(parts[-5:]), flush=True)
            if out is not None:
                atomic_write(out, "\n".join(parts) + "\n")
    except KeyboardInterrupt:
        kept = f"; they are in {out}" if out is not None and done else ""
        print(
            f"walker baselines: stopped after {done} of {len(steps)} section(s){kept}",
            file=sys.stderr,
        )
        raise
    if out is not None:
        print(f"wrote {out}")
    return 0
