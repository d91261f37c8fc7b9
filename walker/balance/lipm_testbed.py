"""A LIPM push-recovery testbed for the balance strategies (no MuJoCo): walks, pushes, survival bisection.

Two closed loops, one per kind of strategy:

* :func:`walk_with_adjuster` for a :class:`~walker.balance.base.StepAdjuster`: the ZMP follows the plan's
  reference plus a DCM feedback (an ankle strategy), ``p = p_ref + k_dcm (xi - xi_ref)``, saturated to the
  support: the sole box of the support foot, or the bounding box of both soles during a double support.
  With ``k_dcm > 1`` small DCM errors decay by themselves; larger ones saturate the ZMP and diverge unless
  the footsteps move. The CoM is propagated exactly (:func:`walker.balance.dcm.propagate`).
* :func:`walk_with_mpc` for the MPC: its own jerk-driven LIPM, the model state fed back every tick.

A push is an instantaneous change of the CoM velocity, ``dv = impulse / mass``. The two loops are
different models (stabiliser, support model, gait), so their survival limits compare strategies within
a loop, not across loops; the MuJoCo walker is where all strategies meet on the same robot.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from walker.balance.base import LipmEstimate, NoAdjustment, StepAdjuster
from walker.balance.capture_point import CapturePointAdjuster, CapturePointParams
from walker.balance.dcm import DcmReference, propagate
from walker.balance.limits import StepAdjustment
from walker.balance.mpc import HerdtMpc, MpcParams
from walker.balance.mpc_qp import SoleRectangle
from walker.gait.footsteps import Footstep, FootstepPlan, Side, other_side


def straight_plan(
    n_steps: int,
    *,
    step_length: float = 0.04,
    width: float = 0.10,
    step_time: float = 0.5,
    double_support: float = 0.1,
    first_side: Side = "right",
    yaw: float = 0.0,
    t0: float = 0.0,
) -> FootstepPlan:
    """Two standing feet, then ``n_steps`` alternating steps of ``step_length`` along heading ``yaw``.

    Footstep 0 (side ``first_side``) is the first support, footstep 1 the other standing foot; each later
    footstep advances ``step_length`` along the heading, ``width / 2`` to its side of the centre line.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    steps = []
    side = first_side
    for i in range(n_steps + 2):
        along = max(0, i - 1) * step_length
        lat = width / 2 if side == "left" else -width / 2
        x, y = c * along - s * lat, s * along + c * lat
        ds = 0.0 if i == 0 else double_support
        steps.append(Footstep(side, x, y, yaw, t0 + i * step_time, t0 + (i + 1) * step_time, ds))
        side = other_side(side)
    return FootstepPlan.of(steps)


def sole_box(step: Footstep, sole: SoleRectangle) -> tuple[np.ndarray, np.ndarray]:
    """[m] (lower, upper) corners of the sole of ``step`` in the world (yaw ignored)."""
    (x0, x1), (y0, y1) = sole.bounds(step.side)
    return np.array([step.x + x0, step.y + y0]), np.array([step.x + x1, step.y + y1])


def support_box(plan: FootstepPlan, t: float, sole: SoleRectangle) -> tuple[np.ndarray, np.ndarray]:
    """The ZMP's allowed box at ``t``: the support sole, or both soles' bounding box in double support."""
    i = plan.index_at(t)
    lo, hi = sole_box(plan[i], sole)
    if i >= 1 and t < plan[i].t_single:
        lo2, hi2 = sole_box(plan[i - 1], sole)
        lo, hi = np.minimum(lo, lo2), np.maximum(hi, hi2)
    return lo, hi


@dataclass
class AdjusterRun:
    """Result of :func:`walk_with_adjuster`."""

    t: np.ndarray  # [s] (n,)
    dcm_error: np.ndarray  # [m] (n, 2) w.r.t. the reference of the plan in force at each tick
    zmp: np.ndarray  # [m] (n, 2)
    plan: FootstepPlan  # final (adjusted) plan
    nominal: FootstepPlan
    adjustments: list[tuple[float, StepAdjustment]] = field(default_factory=list)

    @property
    def max_error(self) -> float:
        """[m] largest DCM error norm of the run."""
        return float(np.max(np.hypot(self.dcm_error[:, 0], self.dcm_error[:, 1])))


def walk_with_adjuster(
    plan: FootstepPlan,
    *,
    omega: float,
    t_end: float,
    push_time: float | None = None,
    push_dv: Sequence[float] | np.ndarray = (0.0, 0.0),
    adjuster: StepAdjuster | None = None,
    k_dcm: float = 2.0,
    saturate: bool = True,
    dt: float = 0.01,
    sole: SoleRectangle | None = None,
) -> AdjusterRun:
    """Walk ``plan`` from its reference DCM; ``push_dv`` [m/s] is added to the CoM velocity at ``push_time``.

    With ``k_dcm = 0`` and ``saturate = False`` the ZMP follows the (piecewise-linear) reference exactly,
    integrated without discretisation error.
    """
    adjuster = adjuster or NoAdjustment()
    sole = sole or SoleRectangle(margin=0.005)
    nominal = plan
    ref = DcmReference(plan, omega)
    c, v = ref.dcm(plan.t_start).copy(), np.zeros(2)
    p = ref.zmp(plan.t_start)
    ts, errs, zmps, adjs = [], [], [], []
    for k in range(round((t_end - plan.t_start) / dt)):
        t = plan.t_start + k * dt
        if push_time is not None and abs(t - push_time) < dt / 2:
            v = v + np.asarray(push_dv, dtype=float)
        adj = adjuster.adjust(LipmEstimate(t, c, v, p), plan, nominal)
        if adj is not None:
            adjs.append((t, adj))
            plan = adj.apply(plan)
        if ref.plan is not plan:
            ref = DcmReference(plan, omega)
        err = c + v / omega - ref.dcm(t)
        p = ref.zmp(t) + k_dcm * err
        rate = ref.zmp_rate(t) if k_dcm == 0 and not saturate else np.zeros(2)
        if saturate:
            p = np.clip(p, *support_box(plan, t, sole))
        ts.append(t)
        errs.append(err)
        zmps.append(p)
        c, v = propagate(c, v, p, rate, dt, omega)
    return AdjusterRun(np.array(ts), np.array(errs), np.array(zmps), plan, nominal, adjs)


@dataclass
class MpcRun:
    """Result of :func:`walk_with_mpc`."""

    t: np.ndarray  # [s] (n,)
    state: np.ndarray  # (n, 3, 2) CoM (c, c', c'') x (x, y) at each tick, before the step
    plan: FootstepPlan  # final plan
    records: list[tuple[float, np.ndarray, FootstepPlan, dict[str, np.ndarray]]]  # if ``keep``
    solve_times: np.ndarray  # [s] (n,) wall time of each tick's optimisation
    error: Exception | None = None  # what stopped the run (MpcInfeasible), if anything


def walk_with_mpc(
    mpc: HerdtMpc,
    plan: FootstepPlan,
    *,
    t_end: float,
    v_cmd: Sequence[float] = (0.1, 0.0),
    push_time: float | None = None,
    push_dv: Sequence[float] | np.ndarray = (0.0, 0.0),
    keep: bool = False,
) -> MpcRun:
    """Closed loop on the MPC's jerk-driven LIPM, starting at rest between the standing feet."""
    from walker.errors import WalkerError

    p = mpc.params
    mpc.velocity_command = np.asarray(v_cmd, dtype=float)
    x = np.zeros((3, 2))
    x[0] = [(plan[0].x + plan[1].x) / 2, (plan[0].y + plan[1].y) / 2]
    ts, xs, recs, times = [], [], [], []
    err: Exception | None = None
    for k in range(round(t_end / p.control_dt)):
        t = plan.t_start + k * p.control_dt
        if push_time is not None and abs(t - push_time) < 1e-9:
            x[1] += np.asarray(push_dv, dtype=float)
        zmp = x[0] - p.com_height / p.gravity * x[2]
        try:
            out = mpc.step(LipmEstimate(t, x[0], x[1], zmp), plan)
        except WalkerError as e:  # infeasible QP (a fall), or a plan too short
            err = e
            break
        if keep:
            recs.append((t, x.copy(), plan, mpc.last_solution))
        ts.append(t)
        xs.append(x.copy())
        times.append(out.solve_time_s)
        plan = out.plan
        x = np.vstack([out.com, out.com_vel, out.com_acc])
    return MpcRun(np.array(ts), np.array(xs), plan, recs, np.array(times), err)


def largest_survived(survives: Callable[[float], bool], hi: float = 2.0, iterations: int = 12) -> float:
    """Bisection for the largest push magnitude in [0, ``hi``] that ``survives`` (assumed monotone)."""
    if not survives(0.0):
        return 0.0
    lo = 0.0
    if survives(hi):
        return hi
    for _ in range(iterations):
        mid = (lo + hi) / 2
        if survives(mid):
            lo = mid
        else:
            hi = mid
    return lo


def survival_table(mass: float = 5.3, iterations: int = 12) -> list[str]:
    """Largest survived CoM velocity change per strategy and direction, as markdown rows.

    Push at 60 % of a 0.5 s step (1.8 s into the adjuster walk, on the left foot; 4.3 s into the MPC
    walk, on the right foot); "toward the swing side" lets the next foot step outward, "toward the
    stance side" would need it to cross. Survival: adjuster walk, DCM error below 0.5 m for 3 s after the
    push; MPC walk, QP feasible and CoM velocity below 1 m/s 3 s after the push.
    """
    cp_prm = CapturePointParams()
    omega = cp_prm.omega
    plan = straight_plan(12)

    def adj_ok(direction: np.ndarray, make: Callable[[], StepAdjuster]) -> Callable[[float], bool]:
        return lambda dv: (
            walk_with_adjuster(
                plan, omega=omega, t_end=4.8, push_time=1.8, push_dv=dv * direction, adjuster=make()
            ).max_error
            < 0.5
        )

    mplan = straight_plan(40, step_length=0.0)
    nominal = walk_with_mpc(HerdtMpc(), mplan, t_end=7.3).plan

    def mpc_ok(direction: np.ndarray, optimize: bool) -> Callable[[float], bool]:
        def ok(dv: float) -> bool:
            run = walk_with_mpc(
                HerdtMpc(MpcParams(optimize_footsteps=optimize)),
                mplan if optimize else nominal,
                t_end=7.3,
                push_time=4.3,
                push_dv=dv * direction,
            )
            return run.error is None and float(np.abs(run.state[-1, 1]).max()) < 1.0

        return ok

    rows = ["| push | none | capture_point | mpc, footsteps fixed | mpc |", "|---|---|---|---|---|"]
    cases = (
        ("lateral, toward the swing side", (0, -1), (0, 1)),
        ("lateral, toward the stance side", (0, 1), (0, -1)),
        ("forward", (1, 0), (1, 0)),
        ("backward", (-1, 0), (-1, 0)),
    )
    for name, d_adj, d_mpc in cases:
        da, dm = np.array(d_adj, dtype=float), np.array(d_mpc, dtype=float)
        vals = [
            largest_survived(adj_ok(da, NoAdjustment), iterations=iterations),
            largest_survived(adj_ok(da, lambda: CapturePointAdjuster(cp_prm)), iterations=iterations),
            largest_survived(mpc_ok(dm, False), iterations=iterations),
            largest_survived(mpc_ok(dm, True), iterations=iterations),
        ]
        rows.append(f"| {name} | " + " | ".join(f"{v:.3f} m/s = {v * mass:.2f} N s" for v in vals) + " |")
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Largest survived push per strategy on the LIPM testbed.")
    ap.add_argument("--mass", type=float, default=5.3, help="robot mass for the impulse column [kg]")
    ap.add_argument("--iterations", type=int, default=12, help="bisection steps (default 12)")
    args = ap.parse_args(argv)
    print("\n".join(survival_table(args.mass, args.iterations)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
