"""The state estimator's two backends side by side: time per ``StateEstimator.update`` and a closed-loop walk.

    python experiments/estimator_backends.py [--repeats 20] [--duration 10]

1. Records: the sensor records (and plan soles) a 3 s closed-loop MuJoCo walk hands its estimator. Each backend
   runs them ``repeats`` times from a fresh estimator (as the walking controller calls it: ``p_world_soles``), in
   this process, interleaved, every call timed on its own; min and median per call, and the largest difference of
   the estimates.
2. Walk: ``walker.bench.walk_loop.run_walk`` (5 cm/s, 1 s steps) for ``duration`` s with
   ``WalkerConfig(kernels="native")`` and ``kernels="python"`` (IK, compliance feedforward and estimator together):
   the largest differences of some log columns.
"""

from __future__ import annotations

import argparse
import gc
import time

import numpy as np

from walker.bench.walk_loop import run_walk
from walker.control import WalkerConfig, nao_like_setup
from walker.estimation import EstimatorConfig, StateEstimator
from walker.gait import WalkCommand


def walk_records() -> list:
    """(record, plan soles by side) of each control tick of a 3 s closed-loop walk."""
    captured = []
    original = StateEstimator.update

    def spy(self, record, p_world_support=None, p_world_soles=None):  # type: ignore[no-untyped-def]
        captured.append((record, {side: p_world_soles[side] for side in ("left", "right")}))
        return original(self, record, p_world_support=p_world_support, p_world_soles=p_world_soles)

    StateEstimator.update = spy  # type: ignore[method-assign]
    try:
        run_walk(WalkCommand(speed_x=0.1, step_duration=0.4), 3.0, probe=False)
    finally:
        StateEstimator.update = original  # type: ignore[method-assign]
    return captured


def time_backends(repeats: int) -> None:
    setup = nao_like_setup()
    soles = setup.sole_positions()
    ticks = walk_records()
    clock = time.perf_counter_ns
    times: dict[str, list[float]] = {"python": [], "native": []}
    last: dict[str, list] = {}
    gc.disable()
    try:
        for _ in range(repeats):
            for backend in times:
                est = StateEstimator(
                    setup.kinematics, EstimatorConfig(setup.frames, backend=backend), soles["left"], soles["right"]
                )
                out = []
                for record, plan in ticks:
                    t0 = clock()
                    e = est.update(record, p_world_soles=plan)
                    times[backend].append((clock() - t0) / 1e3)
                    out.append(e)
                last[backend] = out
    finally:
        gc.enable()
    print(f"StateEstimator.update, {len(ticks)} records x {repeats}, per call [us]:")
    print("| backend | min | median |")
    print("| --- | --- | --- |")
    for backend, us in times.items():
        print(f"| {backend} | {np.min(us):.1f} | {np.median(us):.1f} |")
    worst = 0.0
    for a, b in zip(last["python"], last["native"], strict=True):
        for x, y in ((a.com, b.com), (a.com_velocity, b.com_velocity), (a.base.R_world_base, b.base.R_world_base)):
            worst = max(worst, float(np.max(np.abs(x - y))))
    print(f"largest |python - native| of com, com_velocity, R_world_base: {worst:.3g}")


def compare_walks(duration: float) -> None:
    cmd = WalkCommand(speed_x=0.05, step_duration=1.0)
    logs = {}
    for kernels in ("python", "native"):
        t0 = time.perf_counter()
        res, _ = run_walk(cmd, duration, config=WalkerConfig(kernels=kernels), probe=False)
        logs[kernels] = res.columns
        print(f"{duration:g} s walk, kernels = {kernels!r}: {time.perf_counter() - t0:.2f} s wall")
    a, b = logs["python"], logs["native"]
    for col in ("com_true_x", "com_true_y", "zmp_x", "zmp_y", "com_x", "com_y", "com_odo_x"):
        same_nan = np.array_equal(np.isnan(a[col]), np.isnan(b[col]))
        print(f"  max |python - native| {col}: {np.nanmax(np.abs(a[col] - b[col])):.3g} (NaN rows equal: {same_nan})")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=20, help="runs of the records per backend (default 20)")
    p.add_argument("--duration", type=float, default=10.0, help="[s] the walk (default 10)")
    args = p.parse_args(argv)
    time_backends(args.repeats)
    compare_walks(args.duration)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
