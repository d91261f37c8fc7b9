"""Sweep throughput: runs per minute with 1 and 2 workers, and the runner's overhead per run."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

TITLE = "Sweeps: throughput and runner overhead"

N_PUSH = 32  # push runs per measurement (5 s of simulated walking each): enough to amortise the pool start
N_SLEEP = 16  # synthetic runs of known length for the overhead
SLEEP_S = 0.25


def _push_spec(name: str) -> object:
    from walker.sweep import spec_from_table

    forces = [20.0 + 5.0 * i for i in range(N_PUSH // 2)]
    return spec_from_table(
        {
            "sweep": {"name": name, "target": "push", "scenario": "paper-push", "seeds": [0]},
            "fixed": {"duration": 5.0, "push.duration": 0.05, "push.at": 2.0},
            "grid": {"push.force": forces, "balance.strategy": ["none", "lunge"]},
        }
    )


def _timed(spec: object, workers: int, root: Path) -> float:
    from walker.sweep import run_sweep

    t0 = time.perf_counter()
    run_sweep(spec, root / f"w{workers}-{time.perf_counter_ns()}", workers=workers, progress=False)  # type: ignore[arg-type]
    return time.perf_counter() - t0


def run() -> str:
    from walker.sweep import spec_from_table

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        spec = _push_spec("bench")
        _timed(_push_spec("warm-up"), 2, root)  # disk caches and first imports out of the measurement
        walls = {w: _timed(spec, w, root) for w in (1, 2)}
        cpu = spec_from_table(
            {
                "sweep": {"name": "cpu", "target": "synthetic", "scenario": "x", "seeds": [0]},
                "fixed": {"work": 60000},
                "grid": {"impulse": [0.01 * (i + 1) for i in range(N_PUSH // 2)]},
            }
        )
        cpu_walls = {w: _timed(cpu, w, root) for w in (1, 2)}
        sleepy = spec_from_table(
            {
                "sweep": {"name": "overhead", "target": "synthetic", "scenario": "x", "seeds": [0]},
                "fixed": {"sleep_s": SLEEP_S, "work": 1},
                "grid": {"impulse": [0.01 * (i + 1) for i in range(N_SLEEP)]},
            }
        )
        t_sleep = _timed(sleepy, 1, root)
    overhead = (t_sleep - N_SLEEP * SLEEP_S) / N_SLEEP
    rpm = {w: 60.0 * N_PUSH / t for w, t in walls.items()}
    lines = [
        f"{N_PUSH} push runs (paper gait, 5 s of simulated walking each, none/lunge) through the process pool, "
        "measured in this run; each measurement includes starting the pool and the workers' imports.",
        "",
        "| workers | wall [s] | runs per minute |",
        "|---|---|---|",
    ]
    lines += [f"| {w} | {walls[w]:.1f} | {rpm[w]:.0f} |" for w in (1, 2)]
    lines += [
        "",
        f"Scaling 1 -> 2 workers: **{rpm[2] / rpm[1]:.2f}x** (goal >= 1.8x on 2 cores). For scale, a pure-Python "
        f"CPU-bound target (the synthetic oscillator, {N_PUSH // 2} runs of ~0.3 s) scales "
        f"{cpu_walls[1] / cpu_walls[2]:.2f}x through the same runner in this run (what this machine gives on a "
        "workload without the simulator's memory traffic; it varies by 1.5-2x between runs on these shared cores).",
        "",
        f"Runner overhead: {N_SLEEP} synthetic runs that each hold a worker for {SLEEP_S} s took {t_sleep:.2f} s "
        f"on 1 worker: {overhead * 1000:.0f} ms per run (pool start, pickling, atomic record, summary) = "
        f"**{100 * overhead / 5.0:.2f} % of a 5 s run** (goal <= 5 %).",
    ]
    return "\n".join(lines)
