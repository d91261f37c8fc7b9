"""Control-tick cost of the balance strategies on the LIPM (``python -m walker.balance.bench``).

Times what each strategy adds to a 100 Hz control tick, on a straight walk of 0.5 s steps:

* ``none`` and ``capture_point``: one ``adjust()`` call per tick, the CoM pushed sideways at 1.8 s so the
  capture-point adjuster really works (DCM reference, trigger, clipping, plan update);
* ``mpc``: one ``HerdtMpc.step()`` per tick in closed loop on its own LIPM (two QPs per tick), also
  reported as the solver's own time (DAQP, without the qpsolvers conversions and our vector building).

Wall-clock numbers depend on the machine and its load; run on an idle core for a table.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from walker.balance.base import LipmEstimate, NoAdjustment, StepAdjuster
from walker.balance.capture_point import CapturePointAdjuster
from walker.balance.dcm import DcmReference, propagate
from walker.balance.lipm_testbed import straight_plan
from walker.balance.mpc import HerdtMpc


def time_adjuster(adjuster: StepAdjuster, n_ticks: int = 500, dt: float = 0.01) -> np.ndarray:
    """[s] per-tick ``adjust()`` times on a LIPM walk pushed sideways at 1.8 s."""
    omega = math.sqrt(9.81 / 0.26)
    plan = nominal = straight_plan(int(n_ticks * dt / 0.5) + 4)
    ref = DcmReference(plan, omega)
    c, v = ref.dcm(0.0).copy(), np.zeros(2)
    out = np.empty(n_ticks)
    for k in range(n_ticks):
        t = k * dt
        if k == 180:
            v = v + np.array([0.0, -0.3])
        est = LipmEstimate(t, c, v, ref.zmp(t))
        t0 = time.perf_counter()
        adj = adjuster.adjust(est, plan, nominal)
        if adj is not None:
            plan = adj.apply(plan)
        out[k] = time.perf_counter() - t0
        if ref.plan is not plan:
            ref = DcmReference(plan, omega)
        p = ref.zmp(t) + 2.0 * (c + v / omega - ref.dcm(t))  # DCM feedback, as a stabiliser would
        c, v = propagate(c, v, p, np.zeros(2), dt, omega)
    return out


def time_mpc(n_ticks: int = 500) -> tuple[np.ndarray, np.ndarray]:
    """[s] per-tick ``HerdtMpc.step()`` times and the solver-only part, walking at 0.1 m/s."""
    mpc = HerdtMpc()
    p = mpc.params
    mpc.velocity_command = np.array([0.1, 0.0])
    plan = straight_plan(int(n_ticks * p.control_dt / 0.5) + 8, step_length=0.0)
    x = np.zeros((3, 2))
    total, solver = np.empty(n_ticks), np.empty(n_ticks)
    for k in range(n_ticks):
        t = k * p.control_dt
        est = LipmEstimate(t, x[0], x[1], x[0] - p.com_height / p.gravity * x[2])
        t0 = time.perf_counter()
        res = mpc.step(est, plan)  # includes the plan update, as the walker would need it
        total[k] = time.perf_counter() - t0
        solver[k] = float(mpc.last_solution["solver_time"])
        plan = res.plan
        x = np.vstack([res.com, res.com_vel, res.com_acc])
    return total, solver


def _row(name: str, times: np.ndarray) -> str:
    us = times * 1e6
    return f"| {name} | {np.median(us):.1f} | {np.percentile(us, 99):.1f} |"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=500, help="control ticks per strategy (default 500)")
    args = ap.parse_args(argv)
    mpc_total, mpc_solver = time_mpc(args.ticks)
    rows = [
        "| strategy | median [us] | p99 [us] |",
        "|---|---|---|",
        _row("none", time_adjuster(NoAdjustment(), args.ticks)),
        _row("capture_point", time_adjuster(CapturePointAdjuster(), args.ticks)),
        _row("mpc (step, 2 QPs)", mpc_total),
        _row("mpc (DAQP solver only)", mpc_solver),
    ]
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
