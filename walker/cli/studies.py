"""The studies' commands: ``walker largest-push``, ``walker claim``, ``walker push-report``, ``walker zmp-budget``,
``walker lunge-trace``.

Each writes what ``docs/`` shows; the work is in :mod:`walker.experiments`.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from walker.cli.scenario_args import add_robot_option


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "largest-push",
        help="bisect the largest survived push per strategy, gait and direction",
        description="Bisects the impulse of a 0.01 s push at a fixed gait phase for each step duration, direction "
        "and strategy, in parallel worker processes, and writes a Markdown table.",
    )
    p.add_argument("--out", type=Path, default=Path("results/push/largest_push.md"), help="Markdown file to write")
    add_robot_option(p)
    p.add_argument(
        "--step-durations", type=float, nargs="+", default=None, help="[s] (default: the robot's default gait's)"
    )
    p.add_argument(
        "--directions",
        type=float,
        nargs="+",
        default=None,
        help="push directions [deg], 0 forward, 90 left (default 90 270 0 180)",
    )
    p.add_argument("--strategies", nargs="+", default=["none", "lunge"], help="(default none lunge)")
    p.add_argument("--phase", default="left_single", help="push phase (default left_single)")
    p.add_argument("--progress", type=float, default=0.3, help="[-] how far into the phase (default 0.3)")
    p.add_argument("--tolerance", type=float, default=0.1, help="[N s] bisection tolerance (default 0.1)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE", help="a scenario parameter"
    )
    p.set_defaults(func=_largest_push)

    p = sub.add_parser(
        "claim",
        help="the paper's section-4 claim counted over a push sweep, and where it holds",
        description="Reads a push sweep with balance.strategy none and a lunge (step durations, push phases, "
        "directions, impulses) and writes claim.md, claim.csv and claim.png into it: per push, whether the lunge "
        "needs fewer steps to stabilize and has the smaller ZMP error integral, counted per time to landing.",
    )
    p.add_argument("sweep_dir", help="a push sweep's output folder (summary.parquet)")
    p.set_defaults(func=_claim)

    p = sub.add_parser(
        "push-report",
        help="tabulate every push comparison under a folder",
        description="Reads each */summary.json written by walker push under FOLDER and writes FOLDER/README.md.",
    )
    p.add_argument("folder", nargs="?", default="results/push", help="(default results/push)")
    p.set_defaults(func=_push_report)

    p = sub.add_parser(
        "zmp-budget",
        help="split the ZMP tracking error into the controller's, the physics' and the sensors' shares",
        description="The same gaits on the kinematic plant and in MuJoCo, with exact and with Nao sensors.",
    )
    p.add_argument("--duration", type=float, default=20.0, help="[s] per run (default 20)")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3], help="noise seeds (default 0 1 2 3)")
    p.add_argument("--out", type=Path, default=Path("results/zmp-error-budget.md"), help="Markdown file to write")
    p.set_defaults(func=_zmp_budget)
    register_trace(sub)


def register_trace(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "lunge-trace",
        help="the lunge's decisions on four pushes against the simulator's truth",
        description="Runs the four traced pushes (paper gait, 30 % into a left single support) with and without "
        "the push and writes DIR/traces.md, traces.png and traces.json: each lunge's request against the same "
        "gain on the observer's and on the true deviation.",
    )
    p.add_argument("--out", type=Path, default=Path("results/lunge/traces"), help="output folder")
    p.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE", help="a scenario parameter"
    )
    p.set_defaults(func=_lunge_trace)


def _lunge_trace(args: argparse.Namespace) -> int:
    from walker.cli.scenario_args import overrides
    from walker.experiments.lunge_trace import plot_traces, table, traces
    from walker.outputs import prepare_out_dir, staged_outputs, write_json

    out = prepare_out_dir(str(args.out))
    report = traces(overrides(args, {}))
    text = table(report, _command("lunge-trace"))
    with staged_outputs(out) as stage:
        write_json(stage / "traces.json", report)
        (stage / "traces.md").write_text(text)
        plot_traces(report, stage / "traces.png")
    print(text)
    print(f"wrote {out}")
    return 0


def _command(argv_name: str) -> str:
    return f"walker {argv_name} " + shlex.join(sys.argv[2:])


def _largest_push(args: argparse.Namespace) -> int:
    from walker.cli.scenario_args import overrides
    from walker.experiments.largest_push import largest_push_report
    from walker.outputs import atomic_write, prepare_out_file

    out = prepare_out_file(args.out, suffixes=(".md",), default_name="largest_push.md")
    lines = largest_push_report(args, overrides(args, {"robot": "sim.model"}), _command("largest-push"))
    atomic_write(out, "\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {out}")
    return 0


def _claim(args: argparse.Namespace) -> int:
    from walker.experiments.claim import write_report

    print(write_report(args.sweep_dir).read_text())
    return 0


def _push_report(args: argparse.Namespace) -> int:
    from walker.experiments.push_report import report
    from walker.outputs import atomic_write

    root = Path(args.folder)
    text = report(root)
    atomic_write(root / "README.md", text)
    print(text)
    return 0


def _zmp_budget(args: argparse.Namespace) -> int:
    from walker.experiments.zmp_budget import budget
    from walker.outputs import atomic_write, prepare_out_file

    out = prepare_out_file(args.out, suffixes=(".md",), default_name="zmp-error-budget.md")
    atomic_write(out, budget(args.duration, args.seeds, _command("zmp-budget")))
    print(f"wrote {out}")
    return 0
