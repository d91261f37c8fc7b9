"""Test support for the balance tests: straight-walk footstep plans and a tiny LIPM walk.

In the walk the ZMP follows the plan's reference plus DCM feedback, saturated to the Nao sole of the
support foot (the bounding box of both soles in double support)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from walker.balance.base import LipmEstimate, NoAdjustment
from walker.balance.dcm import DcmReference, propagate
from walker.gait.footsteps import Footstep, FootstepPlan


def straight_walk(n_steps: int, *, step_length: float = 0.04, width: float = 0.10, step_time: float = 0.5,
                  double_support: float = 0.1, first_side: str = "right", yaw: float = 0.0,
                  t0: float = 0.0) -> FootstepPlan:
    """Two standing feet, then ``n_steps`` alternating steps of ``step_length`` along heading ``yaw``.

    Footstep 0 (side ``first_side``) is the first support, footstep 1 the other standing foot; every later
    footstep advances ``step_length`` along the heading and sits ``width / 2`` to its side of the centre line.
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
        side = "left" if side == "right" else "right"
    return FootstepPlan.of(steps)


# Nao left sole around its sole-frame origin, shrunk by 5 mm: x back/front, y inner/outer [m]
SOLE = (-0.050, 0.095, -0.034, 0.047)


def sole_box(step):
    bx, fx, inner, outer = SOLE
    if step.side == "left":
        return np.array([step.x + bx, step.y + inner]), np.array([step.x + fx, step.y + outer])
    return np.array([step.x + bx, step.y - outer]), np.array([step.x + fx, step.y - inner])


def support_box(plan, t):
    i = plan.index_at(t)
    lo, hi = sole_box(plan[i])
    if i >= 1 and t < plan[i].t_single:
        lo2, hi2 = sole_box(plan[i - 1])
        lo, hi = np.minimum(lo, lo2), np.maximum(hi, hi2)
    return lo, hi


@dataclass
class WalkResult:
    t: np.ndarray
    dcm_error: np.ndarray  # (n, 2) w.r.t. the reference of the plan in force at each tick
    zmp: np.ndarray
    plan: object
    nominal: object
    adjustments: list = field(default_factory=list)

    @property
    def max_error(self) -> float:
        return float(np.max(np.hypot(*self.dcm_error.T)))


def walk(plan, *, omega, t_end, push_time=None, push_dv=(0.0, 0.0), adjuster=None, k_dcm=2.0,
         saturate=True, dt=0.01):
    """Simulate from the reference DCM at the plan start; ``push_dv`` [m/s] is added to the CoM velocity."""
    adjuster = adjuster or NoAdjustment()
    nominal = plan
    ref = DcmReference(plan, omega)
    t = plan.t_start
    c, v = ref.dcm(t).copy(), np.zeros(2)
    p = ref.zmp(t)
    ts, errs, zmps, adjs = [], [], [], []
    n = round((t_end - t) / dt)
    for k in range(n):
        t = plan.t_start + k * dt
        if push_time is not None and abs(t - push_time) < dt / 2:
            v = v + np.asarray(push_dv)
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
            lo, hi = support_box(plan, t)
            p = np.clip(p, lo, hi)
        ts.append(t), errs.append(err), zmps.append(p)
        c, v = propagate(c, v, p, rate, dt, omega)
    return WalkResult(np.array(ts), np.array(errs), np.array(zmps), plan, nominal, adjs)


@dataclass
class MpcRun:
    t: np.ndarray
    state: np.ndarray  # (n, 3, 2) CoM (c, c', c'') x (x, y) at each tick, before the step
    plan: object  # final plan
    records: list  # (t, state, plan before the solve, solution dict) at every tick
    solve_times: np.ndarray
    error: Exception | None = None


def mpc_walk(mpc, plan, *, t_end, v_cmd=(0.1, 0.0), push_time=None, push_dv=(0.0, 0.0), keep=False):
    """Closed loop on the jerk-driven LIPM: the model state is fed back to the MPC every tick."""
    p = mpc.params
    mpc.velocity_command = np.asarray(v_cmd, dtype=float)
    x = np.zeros((3, 2))
    x[0] = [(plan[0].x + plan[1].x) / 2, (plan[0].y + plan[1].y) / 2]
    ts, xs, recs, times = [], [], [], []
    err = None
    for k in range(round(t_end / p.control_dt)):
        t = plan.t_start + k * p.control_dt
        if push_time is not None and abs(t - push_time) < 1e-9:
            x[1] += np.asarray(push_dv)
        zmp = x[0] - p.com_height / p.gravity * x[2]
        try:
            out = mpc.step(LipmEstimate(t, x[0], x[1], zmp), plan)
        except Exception as e:  # the caller inspects the failure
            err = e
            break
        if keep:
            recs.append((t, x.copy(), plan, mpc.last_solution))
        ts.append(t), xs.append(x.copy()), times.append(out.solve_time_s)
        plan = out.plan
        x = np.vstack([out.com, out.com_vel, out.com_acc])
    return MpcRun(np.array(ts), np.array(xs), plan, recs, np.array(times), err)
