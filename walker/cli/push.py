"""``walker push --scenario NAME [--force N] ... [--lunge | --no-lunge | --compare] [--video] --out DIR``."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from walker.cli.scenario_args import GAIT_OPTIONS, add_gait_options, build_scenario

PUSH_OPTIONS = {
    **GAIT_OPTIONS,
    "force": "push.force",
    "push_duration": "push.duration",
    "direction": "push.direction",
    "at": "push.at",
    "phase": "push.phase",
    "progress": "push.progress",
}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "push",
        help="push the walking robot, with and without lunges",
        description="Runs a push scenario per balance variant; writes DIR/<variant>.parquet, "
        "DIR/summary.json (variant -> metrics) and DIR/fig4.png.",
    )
    add_gait_options(p, duration_dest="run_duration")
    p.add_argument("--force", type=float, default=None, help="push force [N]")
    p.add_argument("--duration", dest="push_duration", type=float, default=None, help="push duration [s]")
    p.add_argument("--direction", type=float, default=None, help="push direction [deg], 0 forward, 90 left")
    p.add_argument("--at", type=float, default=None, help="push start [s] (earliest start with --phase)")
    p.add_argument(
        "--phase",
        default=None,
        choices=("left_single", "right_single", "double"),
        help="start the push in this gait phase, --progress into it",
    )
    p.add_argument("--progress", type=float, default=None, help="how far into --phase [0, 1)")
    p.add_argument(
        "--balance", default=None, help="balance strategy of a single run: none | lunge | capture_point | mpc"
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument("--lunge", action="store_const", dest="variant", const="lunge", help="= --balance lunge")
    group.add_argument("--no-lunge", action="store_const", dest="variant", const="none", help="= --balance none")
    group.add_argument(
        "--compare", action="store_const", dest="variant", const="compare", help="run both: lunge and none"
    )
    p.add_argument("--video", action="store_true", help="also render DIR/<variant>.mp4 (headless)")
    p.set_defaults(func=_run)


def variants(args: argparse.Namespace, scenario_strategy: str) -> list[str]:
    from walker.errors import ConfigError

    if args.variant and args.balance and args.variant != args.balance:
        raise ConfigError(f"--balance {args.balance} contradicts --{args.variant.replace('none', 'no-lunge')}")
    if args.variant == "compare":
        return ["lunge", "none"]
    return [args.variant or args.balance or scenario_strategy]


def _run(args: argparse.Namespace) -> int:
    if args.video:
        os.environ.setdefault("MUJOCO_GL", "egl")
        os.environ.setdefault("LP_NUM_THREADS", "1")
    from walker.experiments.figures import plot_compare
    from walker.experiments.run import run_scenario

    mapping = {**PUSH_OPTIONS, "run_duration": "duration"}
    mapping.pop("duration")
    scenario = build_scenario(args, mapping)
    names = variants(args, scenario.balance.strategy)
    runs = {name: scenario.with_params({"balance.strategy": name}) for name in names}  # all validated first
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary, logs = {}, {}
    for name, sc in runs.items():
        outcome = run_scenario(sc, progress=True, video=out / f"{name}.mp4" if args.video else None)
        outcome.write(out / f"{name}.parquet")
        summary[name] = {
            **outcome.metrics,
            "status": outcome.status,
            "reason": outcome.reason,
            "push_time_s": outcome.push_time,
            "step_modifications": outcome.events,
        }
        logs[name] = outcome.columns
        m = outcome.metrics
        print(
            f"{name:6s}: {outcome.status} ({outcome.reason or 'ran to the end'}); steps to stabilize "
            f"{m.get('steps_to_stabilize')}, ZMP error integral after the push "
            f"{m.get('zmp_error_integral_after_push', float('nan')):.4f} m s"
        )
    (out / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=True, default=float) + "\n")
    p = scenario.push
    title = (
        f"{scenario.name}: {p.force:g} N x {p.duration:g} s = {p.impulse:g} N s at {p.direction:g} deg, "
        f"{scenario.gait.speed_x:g} m/s, {scenario.gait.step_duration:g} s steps"
    )
    plane = "y" if abs(abs(p.direction) % 180 - 90) < 45 else "x"
    plot_compare(
        {"with lunge" if k == "lunge" else "without" if k == "none" else k: v for k, v in logs.items()},
        out / "fig4.png",
        plane=plane,
        title=title,
    )
    print(f"wrote {out}/summary.json, fig4.png and {', '.join(f'{n}.parquet' for n in names)}")
    return 0
