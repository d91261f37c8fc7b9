"""``walker walk [--robot NAME|PATH] --speed-x 0.05 --step-duration 1.0 --duration 30 [--speed-y V] [--turn W]
--out DIR``."""

from __future__ import annotations

import argparse

from walker.cli.scenario_args import GAIT_OPTIONS, add_gait_options, build_scenario


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "walk",
        help="walk (in MuJoCo, or on a plant of --scenario) and log it",
        description="Walks the robot with the whole-body walker (no push) and writes "
        "DIR/log.parquet, DIR/summary.json and DIR/zmp.png (all three or, on an error, none).",
    )
    add_gait_options(p)
    from walker.balance.registry import STRATEGIES

    p.add_argument("--balance", choices=tuple(STRATEGIES), default=None, help="balance strategy (default none)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from walker.experiments.figures import display_status, plot_walk
    from walker.experiments.run import run_scenario
    from walker.outputs import prepare_out_dir, staged_outputs, write_json

    out = prepare_out_dir(args.out)  # before the run: a bad --out costs no simulation
    mapping = {**GAIT_OPTIONS, "balance": "balance.strategy"}
    scenario = build_scenario(args, mapping, base={"push.force": 0.0, "balance.strategy": "none"})
    outcome = run_scenario(scenario, truth=scenario.sim.plant == "mujoco", progress=True)
    shown = display_status(outcome.status, outcome.push_time is not None)
    g = scenario.gait
    import sys

    summary = {
        **outcome.metrics,
        "status": outcome.status,
        "reason": outcome.reason,
        "seed": scenario.seed,
        "plant": scenario.sim.plant,
        "robot": scenario.sim.model,
        "sensing": outcome.sensing,
        "mujoco_imported": any(m == "mujoco" or m.startswith("mujoco.") for m in sys.modules),
    }
    with staged_outputs(out) as stage:
        outcome.write(stage / "log.parquet")
        plot_walk(
            outcome.columns,
            stage / "zmp.png",
            title=f"walk {g.speed_x:g} m/s x, {g.speed_y:g} m/s y, {g.turn_rate:g} rad/s, {g.step_duration:g} s "
            f"steps: {shown} at {outcome.t_end:.2f} s",
        )
        write_json(stage / "summary.json", summary)
    print(
        f"{scenario.robot().description.name}: {shown} after {outcome.t_end:.2f} s "
        f"({outcome.reason or 'ran to the end'}); median ZMP error "
        f"{summary.get('median_zmp_error_m', float('nan')) * 100:.2f} cm; wrote {out}"
    )
    if outcome.sensing.get("foot_force_fallback") == "true":
        print(f"foot force: {outcome.sensing['foot_force']}")
    return 0
