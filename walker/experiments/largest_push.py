"""The largest survived push of each balance strategy, side by side: ``walker largest-push [--robot NAME|PATH]
--out results/push/largest_push.md``.

For each gait (step duration), push direction and strategy, :func:`walker.experiments.bisect_push.largest_survived`
bisects the impulse of a 0.01 s push (the paper's duration) delivered at a fixed gait phase. All bisections run in
one invocation, in parallel worker processes, so the numbers compare. On another robot than nao_like the
bisection's first bracket and its ceiling scale as the robot's pushes do (:func:`walker.robots.derive.
impulse_scale`), and the gait is the robot's default unless the step durations are given.
"""

from __future__ import annotations

import time
from typing import Any

from walker.experiments.bisect_push import bisect_many

DIRECTIONS = {
    "lateral (left, 90 deg)": 90.0,
    "lateral (right, 270 deg)": 270.0,
    "sagittal (forward, 0 deg)": 0.0,
    "sagittal (backward, 180 deg)": 180.0,
}


def largest_push_report(args: Any, extra: dict[str, Any], command: str) -> list[str]:
    """The Markdown lines of the table (``args``: the options of ``walker largest-push``; ``extra`` further
    scenario parameters, ``sim.model`` among them; ``command`` what made it)."""
    from walker.experiments.scenario import load_scenario
    from walker.robots.derive import impulse_scale

    base = load_scenario("paper-push").with_params({k: v for k, v in extra.items() if k == "sim.model"})
    robot = base.robot()
    scale = impulse_scale(robot.extras.geometry)
    tolerance = args.tolerance
    step_durations = args.step_durations or [base.gait.step_duration]
    directions = DIRECTIONS if args.directions is None else {_direction_name(d): d for d in args.directions}
    configs = [
        {
            **extra,
            "gait.step_duration": T,
            "push.phase": args.phase,
            "push.progress": args.progress,
            "push.direction": d,
            "push.duration": 0.01,
            "balance.strategy": s,
            "duration": 8.0,
        }
        for T in step_durations
        for d in directions.values()
        for s in args.strategies
    ]
    t0 = time.perf_counter()
    results = bisect_many(
        "paper-push", configs, workers=args.workers, lo=0.0, hi=scale, tolerance=tolerance, max_impulse=12.0 * scale
    )
    wall = time.perf_counter() - t0
    table = {
        (c["gait.step_duration"], c["push.direction"], c["balance.strategy"]): r
        for c, r in zip(configs, results, strict=True)
    }
    lines = [
        "# Largest survived push, by strategy",
        "",
        f"`{command}` ({wall:.0f} s on {args.workers} workers). Robot {robot.description.name} "
        f"({robot.extras.geometry.mass:.1f} kg), {base.gait.speed_x:g} m/s, 0.01 s pushes at the origin of its "
        f"{base.push.body} body, starting {100 * args.progress:.0f} % into a {args.phase.replace('_', ' ')} "
        f"support after 2 s; bisection to {tolerance:.3g} N s on the impulse. "
        "A run survives when it walks on to the end (8 s) without a fall.",
        "",
        "| step duration | push | "
        + " | ".join(f"{s} [N s]" for s in args.strategies)
        + (" | lunge / none |" if {"lunge", "none"} <= set(args.strategies) else " |"),
        "|---|---|" + "---|" * len(args.strategies) + ("---|" if {"lunge", "none"} <= set(args.strategies) else ""),
    ]
    for T in step_durations:
        for name, d in directions.items():
            cells = [f"{table[(T, d, s)].largest_survived_Ns:.2f}" for s in args.strategies]
            row = f"| {T:g} s | {name} | " + " | ".join(cells) + " |"
            if {"lunge", "none"} <= set(args.strategies):
                none = table[(T, d, "none")].largest_survived_Ns
                lunge = table[(T, d, "lunge")].largest_survived_Ns
                row += f" {lunge / none:.2f}x |" if none > 0 else " - |"
            lines.append(row)
    lines += ["", "How the smallest failing push of each bisection ended:", ""]
    for (T, d, s), r in table.items():
        lines.append(
            f"- {T:g} s steps, {d:g} deg, {s}: survived {r.largest_survived_Ns:.2f} N s, failed at "
            f"{r.smallest_failed_Ns:.2f} N s ({r.failure or 'no failure up to the maximum'}); {r.runs} runs"
        )
    return lines


def _direction_name(direction: float) -> str:
    for name, d in DIRECTIONS.items():
        if d == direction % 360.0:
            return name
    return f"{direction:g} deg"
