"""The Herdt MPC driving the MuJoCo walker: the pattern-generator path of :class:`WalkingController`.

With ``WalkingController(..., pattern=MpcWalkerPattern(...))`` steps 4-5 of the controller's tick (reference
window + preview control) are replaced by :meth:`MpcWalkerPattern.control`; estimation, observer (with its
delay compensation), swing feet, IK and servos stay the controller's own. Each tick:

1. the observer-corrected state x_hat(k) = (c, c', p) per plane becomes the MPC's initial state
   (c, c', c'' = omega^2 (c - p)), an exact change of variables of the LIPM;
2. :class:`~walker.balance.mpc.HerdtMpc` solves its two QPs (jerks and footstep positions) on the current plan,
   which supplies step timing and sides (the feet on the ground are fixed);
3. the footsteps it chose become the controller's plan (``controller.replan``: the swing in progress is
   retargeted smoothly, landed feet never move, the feet point masses' terms follow);
4. the MPC's ZMP at t(k + 1) is handed back as the ZMP rate u(k) = (p_mpc(k + 1) - p(k)) / dt, so the controller
   advances x_hat with its own cart-table model x(k + 1) = A0 x(k) + b u(k) and its observer sees exactly the
   inputs it was sent. Why not the MPC's CoM directly: the observer's delay compensation replays the past inputs
   through A0; a state the inputs do not explain would be a hidden second model. The MPC's jerk model and the
   Euler cart table differ by O(dt^2) per tick, which the next tick's re-solve absorbs.

If a QP is infeasible (no ZMP path inside the support polygon within the step limits: the MPC's own statement
that the robot is lost) the ZMP is held (u = 0) and the tick counted in :attr:`infeasible_ticks`; the fall
detector then ends the run as for any other strategy. Raising would abort the closed loop and lose the log.

The velocity command is the scenario's gait speed while the plan walks (from the first footstep's lift-off to
the last footstep's landing) and zero before and after, so standing phases are not pulled forward.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from walker.balance.base import LipmEstimate
from walker.balance.mpc import HerdtMpc, MpcInfeasible


class MpcWalkerPattern:
    """Pattern generator hook of :class:`walker.control.WalkingController` around a :class:`HerdtMpc`.

    Args:
        mpc: the MPC (its ``control_dt``, ``com_height``, ``gravity`` must be the controller's).
        speed: [m/s] (v_x, v_y) walking speed it tracks while the plan walks.
    """

    name = "mpc"

    def __init__(self, mpc: HerdtMpc, speed: tuple[float, float]) -> None:
        self.mpc = mpc
        self.speed = np.asarray(speed, dtype=float)
        self.infeasible_ticks = 0
        self.planned_zmp: np.ndarray | None = None  # [m] (2,) the MPC's ZMP for t(k + 1), set by tick k
        self.zmp_ref_now: np.ndarray | None = None  # [m] (2,) its ZMP for t(k), what tick k logs as zmp_ref
        self.solve_time_s = 0.0  # [s] wall time of the last tick's QPs (qpsolvers' own timing)
        self._nominal: Any = None
        self._plan: Any = None

    @property
    def events(self) -> list[dict[str, Any]]:
        """One summary record: infeasible ticks and the largest footstep change w.r.t. the gait's plan."""
        change = np.zeros(2)
        if self._plan is not None:
            for a, b in zip(self._plan.steps, self._nominal.steps, strict=True):
                change = np.maximum(change, np.abs([a.x - b.x, a.y - b.y]))
        return [{"infeasible_ticks": self.infeasible_ticks, "max_footstep_change_m": change.tolist()}]

    def velocity(self, t: float, plan: Any) -> np.ndarray:
        """[m/s] the command at ``t``: the gait speed while walking (first lift-off .. last landing), else 0."""
        walking = len(plan) > 2 and plan[1].t_end <= t < plan[len(plan) - 1].t_begin
        return self.speed if walking else np.zeros(2)

    def control(self, controller: Any, k: int) -> np.ndarray:
        """u(k) [m/s] (2,): the ZMP rate that puts the controller's ZMP where the MPC plans it at t(k + 1)."""
        if self._nominal is None:
            self._nominal = controller.plan
        x = controller.x_hat
        self.zmp_ref_now = x[2].copy() if self.planned_zmp is None else self.planned_zmp
        t = controller.time(k)
        plan = controller.plan
        self.mpc.velocity_command = self.velocity(t, plan)
        t0 = time.perf_counter()
        try:
            out = self.mpc.step(LipmEstimate(t, x[0], x[1], x[2]), plan)
        except MpcInfeasible:
            self.infeasible_ticks += 1
            self.solve_time_s = time.perf_counter() - t0
            self.planned_zmp = x[2].copy()
            return np.zeros(2)
        self.solve_time_s = out.solve_time_s
        if out.plan is not plan:  # the feet trajectory and the feet point masses' terms follow the new footsteps
            controller.replan(out.plan)
        self._plan = out.plan
        self.planned_zmp = np.asarray(out.zmp, dtype=float)
        return (self.planned_zmp - x[2]) / controller.dt
