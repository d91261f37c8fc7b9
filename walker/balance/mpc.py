"""Linear MPC walking pattern generator with automatic footstep placement (Herdt, Diedam, Wieber et al. 2010).

Model, per horizontal plane: the CoM state ``x = (c, c', c'')`` is driven by a piecewise-constant jerk
``u`` held over the sample time ``T``; the ZMP is ``z = c - (z_c / g) c''``. Over ``N`` samples
(``t + jT``, ``j = 1..N``) the predictions are linear in the initial state and the jerks::

    C' = P_vs x + P_vu U,      Z = P_zs x + P_zu U                               (prediction)

Decision variables per plane: ``w = (U, F)`` with the ``N`` jerks and the positions ``F`` of the ``m``
footsteps that land inside the horizon (the current support foot ``f_c`` is on the ground and fixed).
The support foot at sample ``j`` comes from the plan's timing; ``Z_ref = U_c f_c + U_f F + o`` is the
centre of that foot's sole rectangle (``o`` = rectangle centre relative to the sole origin). Cost::

    J = a/2 |C' - v_cmd|^2 + b/2 |Z - Z_ref|^2 + g/2 |U|^2       (velocity tracking, ZMP centring, jerk)

This is Herdt's cost: it has no reference ZMP trajectory; footsteps emerge from the speed command.
Constraints, at every sample: the ZMP inside the (shrunk, axis-aligned) sole rectangle of the support
foot; every new footstep within reach of the previous one (``StepLimits``: ``|dx| <= max_length``,
lateral distance in ``[min_width, max_width]`` on its own side, hence no crossing).

Building and running are split: the QP matrices depend only on which samples fall on which footstep (the
*support pattern*), so they are built once per pattern and cached; each tick only the gradient and the
constraint bounds are computed from the measured state (matrix-vector products). The two planes share
the Hessian and constraint matrix and are solved as two small QPs.

Solver: DAQP through qpsolvers (dense dual active-set). The QPs are small (N + m <= ~20 variables,
~2N + 2m inequalities) and dense, for which an active-set method is fast, exact at the solution (no ADMM
tolerance drift as with OSQP) and deterministic; it accepts the previous solution as a warm start.

Limitations: yaw is fixed at zero (straight walks; plans with turning feet are rejected); double supports
are modelled as support on the new foot (as in Herdt 2010), except the initial stance on both standing
feet; the ZMP is only constrained at the samples; the swing foot may move until it lands (unless
``freeze_before_touchdown``); step timing is the plan's; there is no terminal (capturability) constraint,
so a state that is already lost can stay feasible for a while before the QP turns infeasible.
"""

from __future__ import annotations

import bisect
import time
from dataclasses import replace

import numpy as np
from qpsolvers import Problem, solve_problem

from walker.balance.base import LipmEstimate, PatternOutput
from walker.balance.mpc_qp import (
    MpcParams,
    PatternQp,
    Prediction,
    SoleRectangle,
    build_pattern_qp,
    build_prediction,
    jerk_model,
)
from walker.errors import ConfigError, SimulationError
from walker.gait.footsteps import FootstepPlan

__all__ = [
    "HerdtMpc",
    "MpcInfeasible",
    "MpcParams",
    "PatternQp",
    "Prediction",
    "SoleRectangle",
    "build_pattern_qp",
    "build_prediction",
    "jerk_model",
]


class MpcInfeasible(SimulationError):
    """The MPC found no motion keeping the ZMP in the support polygon: the robot cannot recover."""


class HerdtMpc:
    """The ``mpc`` pattern generator: one QP per plane and control tick, footsteps as decision variables."""

    name = "mpc"

    def __init__(self, params: MpcParams | None = None) -> None:
        self.params = params or MpcParams()
        self.prediction = build_prediction(self.params)
        self.velocity_command = np.zeros(2)  # [m/s] (v_x, v_y) tracked by the cost
        self._cache: dict[tuple[tuple[int, ...], int], PatternQp] = {}
        self._warm: dict[tuple[tuple[int, ...], int, int], np.ndarray] = {}
        self.last_solution: dict[str, np.ndarray] = {}

    def reset(self) -> None:
        self._warm.clear()
        self.last_solution = {}

    def pattern_qp(self, pattern: tuple[int, ...], first_free: int) -> PatternQp:
        key = (pattern, first_free)
        qp = self._cache.get(key)
        if qp is None:
            qp = self._cache[key] = build_pattern_qp(pattern, first_free, self.prediction, self.params)
        return qp

    def support_pattern(self, t: float, plan: FootstepPlan) -> tuple[int, tuple[int, ...], int]:
        """Current support index, the support footstep of every sample (relative), the first free one.

        Footsteps 0 and 1 are the standing feet and stay fixed, and so does a swing foot that lands
        within ``freeze_before_touchdown``; every later footstep inside the horizon is a decision variable.
        """
        ends = [s.t_end for s in plan]  # FootstepPlan.index_at, once for all samples
        last = len(plan) - 1
        cur = min(bisect.bisect_right(ends, t), last)
        T, n = self.params.sample_time, int(self.params.horizon)
        pattern = tuple(min(bisect.bisect_right(ends, t + (j + 1) * T), last) - cur for j in range(n))
        first_free = max(1, 2 - cur)
        if first_free == 1 and cur + 1 < len(plan) and plan[cur + 1].t_begin - t < self.params.freeze_before_touchdown:
            first_free = 2
        return cur, pattern, first_free

    def _sample_bounds(
        self, qp: PatternQp, axis: int, cur: int, plan: FootstepPlan
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per sample: ZMP bounds and centring target, relative to a free footstep or absolute."""
        sole = self.params.sole
        k = len(qp.supports)
        lo, hi, ref = np.empty(k), np.empty(k), np.empty(k)
        for i, s in enumerate(qp.supports):  # at most a handful of distinct support footsteps
            f = plan[cur + s]
            (b_lo, b_hi), centre = sole.bounds(f.side)[axis], sole.centre(f.side)[axis]
            if s >= qp.first_free:
                lo[i], hi[i], ref[i] = b_lo, b_hi, centre
                continue
            pos = (f.x, f.y)[axis]
            lo[i], hi[i], ref[i] = pos + b_lo, pos + b_hi, pos + centre
            if cur + s == 0:  # initial stance: both standing feet on the ground (double support)
                g = plan[1]
                (g_lo, g_hi), g_pos = sole.bounds(g.side)[axis], (g.x, g.y)[axis]
                lo[i], hi[i] = min(lo[i], g_pos + g_lo), max(hi[i], g_pos + g_hi)
                ref[i] = (ref[i] + g_pos + sole.centre(g.side)[axis]) / 2
        return lo[qp.support_of_sample], hi[qp.support_of_sample], ref[qp.support_of_sample]

    def qp_vectors(
        self, qp: PatternQp, axis: int, x: np.ndarray, cur: int, plan: FootstepPlan
    ) -> tuple[np.ndarray, np.ndarray]:
        """Gradient and constraint upper bounds for plane ``axis`` from the CoM state ``x`` = (c, c', c'')."""
        lim = self.params.limits
        m = qp.n_steps
        lo, hi, ref = self._sample_bounds(qp, axis, cur, plan)
        grad = qp.kx @ x + qp.kv * self.velocity_command[axis] + qp.kz @ ref
        zs = self.prediction.pzs @ x
        first = cur + qp.first_free
        if axis == 0:
            s_lo, s_hi = np.full(m, -lim.max_length), np.full(m, lim.max_length)
        else:
            bnd = np.array([lim.lateral_bounds(plan[first + k].side) for k in range(m)]).reshape(m, 2)
            s_lo, s_hi = bnd[:, 0].copy(), bnd[:, 1].copy()
        if m:
            prev = plan[first - 1]
            s_lo[0] += (prev.x, prev.y)[axis]
            s_hi[0] += (prev.x, prev.y)[axis]
        return grad, np.concatenate([hi - zs, zs - lo, s_hi, -s_lo])

    def solve(self, t: float, state: np.ndarray, plan: FootstepPlan) -> dict[str, np.ndarray]:
        """Solve both planes' QPs at time ``t`` for the CoM state ``state`` (3, 2) = (c, c', c'') x (x, y).

        Returns per plane the jerks ``u_x`` (N,), the free footsteps ``f_x`` (m,) and the inequality
        multipliers ``z_x``, likewise for y, plus ``cur``, ``first_free`` and ``solver_time`` [s]. Raises
        :class:`MpcInfeasible` if a QP has no solution.
        """
        p = self.params
        if any(abs(s.yaw) > 1e-9 for s in plan):
            raise ConfigError("HerdtMpc supports straight walks only: every footstep yaw must be 0")
        cur, pattern, first_free = self.support_pattern(t, plan)
        if cur + max(pattern) >= len(plan) - 1:
            raise ConfigError(
                f"HerdtMpc: the plan ends before the horizon (t = {t:g} s, "
                f"horizon {p.horizon * p.sample_time:g} s, plan end {plan.t_final:g} s)"
            )
        qp = self.pattern_qp(pattern, first_free)
        n, m = len(pattern), qp.n_steps
        out: dict[str, np.ndarray] = {"cur": np.array(cur), "first_free": np.array(first_free)}
        solver_time = 0.0
        for axis, key in enumerate("xy"):
            grad, h = self.qp_vectors(qp, axis, state[:, axis], cur, plan)
            hess, gmat = qp.hess, qp.g_matrix
            f_plan = np.array([(plan[cur + first_free + k].x, plan[cur + first_free + k].y)[axis] for k in range(m)])
            if not p.optimize_footsteps:  # substitute F = plan positions; drop the footstep rows
                grad = grad[:n] + hess[:n, n:] @ f_plan
                h = h[: 2 * n] - gmat[: 2 * n, n:] @ f_plan
                hess, gmat = qp.reduced
            wkey = (pattern, first_free, axis)
            init = self._warm.get(wkey) if p.warm_start else None
            sol = solve_problem(Problem(hess, grad, gmat, h), solver=p.solver, initvals=init)
            if not sol.found or sol.x is None:
                raise MpcInfeasible(
                    f"MPC QP ({key}) infeasible at t = {t:.3f} s: the ZMP cannot stay in "
                    "the support polygon within the step limits"
                )
            w = np.asarray(sol.x)
            solver_time += float(sol.solve_time or 0.0)
            self._warm[wkey] = w
            out[f"u_{key}"] = w[:n]
            out[f"f_{key}"] = w[n:] if p.optimize_footsteps else f_plan
            out[f"z_{key}"] = np.asarray(sol.z)
        out["solver_time"] = np.array(solver_time)
        self.last_solution = out
        return out

    def step(self, est: LipmEstimate, plan: FootstepPlan) -> PatternOutput:
        """One control tick: solve, apply the first jerk for ``control_dt``, return the CoM reference."""
        p = self.params
        state = np.vstack([est.com, est.com_vel, est.com_acc(p.omega)])
        t0 = time.perf_counter()
        sol = self.solve(est.t, state, plan)
        elapsed = time.perf_counter() - t0
        a, b = jerk_model(p.control_dt)
        u0 = np.array([sol["u_x"][0], sol["u_y"][0]])
        nxt = a @ state + np.outer(b, u0)
        first = int(sol["cur"]) + int(sol["first_free"])
        new_plan = self.plan_with_footsteps(plan, first, sol["f_x"], sol["f_y"])
        zmp = nxt[0] - p.com_height / p.gravity * nxt[2]
        return PatternOutput(nxt[0], nxt[1], nxt[2], zmp, new_plan, elapsed)

    @staticmethod
    def plan_with_footsteps(plan: FootstepPlan, first: int, fx: np.ndarray, fy: np.ndarray) -> FootstepPlan:
        """``plan`` with footsteps ``first, first+1, ...`` moved to ``(fx, fy)``.

        Footsteps beyond the horizon keep their positions: only their side and timing matter to the MPC,
        which chooses their positions once they enter the horizon.
        """
        steps = list(plan.steps)
        changed = False
        for k in range(len(fx)):
            f = steps[first + k]
            x, y = float(fx[k]), float(fy[k])
            if (x, y) != (f.x, f.y):
                steps[first + k] = replace(f, x=x, y=y)
                changed = True
        return FootstepPlan(tuple(steps)) if changed else plan
