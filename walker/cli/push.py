"""``walker push [--robot NAME|PATH] --scenario NAME [--force N] [--push-duration S] [--duration S] ... [--lunge |
--no-lunge | --compare] [--video] --out DIR``.

``--duration`` is the length of the run, as in every command; the push's own length is ``--push-duration`` (a
push that would outlast the run is refused). ``--run-duration`` is an older name of ``--duration``.
"""

from __future__ import annotations

import argparse
import os

from walker.cli.scenario_args import GAIT_OPTIONS, add_gait_options, build_scenario

PUSH_OPTIONS = {  # option dest -> dotted scenario parameter (GAIT_OPTIONS: --duration is the run's length)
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
    add_gait_options(p, duration_aliases=("--run-duration",))
    p.add_argument("--force", type=float, default=None, help="push force [N]")
    p.add_argument(
        "--push-duration", dest="push_duration", type=float, default=None, help="push duration [s] (not the run's)"
    )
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

    flag = f"--{args.variant.replace('none', 'no-lunge')}" if args.variant else None
    if args.variant and args.balance and args.variant != args.balance:
        raise ConfigError(f"--balance {args.balance} contradicts {flag}")
    chosen = f"--balance {args.balance}" if args.balance else flag
    for item in args.overrides:
        if chosen and item.partition("=")[0].strip() == "balance.strategy":
            raise ConfigError(f"balance.strategy is set twice: by {chosen} and by --set {item}; give it once")
    if args.variant == "compare":
        return ["lunge", "none"]
    return [args.variant or args.balance or scenario_strategy]


def _run(args: argparse.Namespace) -> int:
    if args.video:
        os.environ.setdefault("MUJOCO_GL", "egl")
        os.environ.setdefault("LP_NUM_THREADS", "1")
    from walker.experiments.figures import display_status, plot_compare
    from walker.experiments.run import run_scenario
    from walker.outputs import prepare_out_dir, staged_outputs, write_json

    out = prepare_out_dir(args.out)  # before the runs: a bad --out costs no simulation
    scenario = build_scenario(args, PUSH_OPTIONS)
    names = variants(args, scenario.balance.strategy)
    runs = {name: scenario.with_params({"balance.strategy": name}) for name in names}  # all validated first
    summary, logs, ends = {}, {}, {}
    with staged_outputs(out) as stage:  # every file of the comparison, or (on an error) none
        for name, sc in runs.items():
            outcome = run_scenario(sc, progress=True, video=stage / f"{name}.mp4" if args.video else None)
            outcome.write(stage / f"{name}.parquet")
            summary[name] = {
                **outcome.metrics,
                "status": outcome.status,
                "reason": outcome.reason,
                "push_time_s": outcome.push_time,
                "step_modifications": outcome.events,
                "sensing": outcome.sensing,
            }
            label = "with lunge" if name == "lunge" else "without" if name == "none" else name
            logs[label] = outcome.columns
            ends[label] = (outcome.status, outcome.t_end)
            m = outcome.metrics
            shown = display_status(outcome.status, outcome.push_time is not None)
            print(
                f"{name:6s}: {shown} at {outcome.t_end:.2f} s ({outcome.reason or 'ran to the end'}); steps to "
                f"stabilize {m.get('steps_to_stabilize')}, ZMP error integral after the push "
                f"{m.get('zmp_error_integral_after_push', float('nan')):.4f} m s"
            )
        write_json(stage / "summary.json", summary)
        p = scenario.push
        title = (
            f"{scenario.robot().description.name}, {scenario.name}: {p.force:g} N x {p.duration:g} s = "
            f"{p.impulse:g} N s at {p.direction:g} deg, {scenario.gait.speed_x:g} m/s, "
            f"{scenario.gait.step_duration:g} s steps"
        )
        plane = "y" if abs(abs(p.direction) % 180 - 90) < 45 else "x"
        plot_compare(logs, stage / "fig4.png", plane=plane, title=title, outcomes=ends)
    if outcome.sensing.get("foot_force_fallback") == "true":
        print(f"foot force: {outcome.sensing['foot_force']}")
    print(f"wrote {out}/summary.json, fig4.png and {', '.join(f'{n}.parquet' for n in names)}")
    return 0
