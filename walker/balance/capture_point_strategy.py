"""The capture-point baseline driving the MuJoCo walker (the paper's lunge's closest peer).

Each tick the DCM of the walker's state estimate, xi = c + dc/omega (from the observer-corrected state x_hat),
is compared with the DCM of the walker's own reference ZMP, the bounded solution of xi' = omega (xi - p_ref)
evaluated backwards over the reference array (exact for a ZMP constant over each frame):
xi_ref(k) = exp(-omega dt) xi_ref(k + 1) + (1 - exp(-omega dt)) p_ref(k). Above the trigger threshold the next
footstep moves by the error propagated to its landing, delta = e exp(omega T) / kappa(d) (CP-1 of
:mod:`walker.balance.capture_point`), within the same kinematic limits as the lunge; the reference ZMP is then
regenerated from the moved footsteps (the ZMP path of the new plan), so it stays the plan's own reference.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.signal import lfilter

from walker.balance.capture_point import step_offset
from walker.balance.limits import StepLimits, TriggerThreshold, distribute


def reference_dcm(ref: np.ndarray, omega: float, dt: float) -> np.ndarray:
    """[m] (frames, 2) bounded DCM of a reference ZMP array held constant after its last frame."""
    a = math.exp(-omega * dt)
    rev = ref[::-1]
    zi = np.array([a * rev[0]])  # the held end value: xi = p there
    out = np.empty_like(ref)
    for p in range(ref.shape[1]):
        out[:, p] = lfilter([1.0 - a], [1.0, -a], rev[:, p], zi=zi[:, p])[0][::-1]
    return out


class CapturePointStrategy:
    """Balance hook of :class:`walker.control.WalkingController` for capture-point step adjustment."""

    name = "capture_point"

    def __init__(self, limits: StepLimits, trigger: TriggerThreshold, freeze_before_touchdown: float = 0.05) -> None:
        self.limits, self.trigger, self.freeze = limits, trigger, float(freeze_before_touchdown)
        self._engaged = False
        self._nominal: Any = None
        self._dcm: np.ndarray | None = None
        self._dcm_of: int | None = None
        self.steps: dict[int, dict[str, Any]] = {}

    @property
    def events(self) -> list[dict[str, Any]]:
        return [{"footstep": i, **{k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in s.items()}}
                for i, s in sorted(self.steps.items())]

    def dcm_error(self, controller: Any) -> np.ndarray:
        omega = controller.lipm.omega
        if self._dcm is None or self._dcm_of != id(controller.plan):
            self._dcm = reference_dcm(controller.ref, omega, controller.dt)
            self._dcm_of = id(controller.plan)
        x = controller.x_hat
        k = min(controller.k, len(self._dcm) - 1)
        return x[0] + x[1] / omega - self._dcm[k]

    def update(self, controller: Any, T: int, e_now: np.ndarray, delta: np.ndarray) -> None:
        from walker.control.walking_controller import Modification

        if self._nominal is None:
            self._nominal = controller.plan
        err = self.dcm_error(controller)
        self._engaged = self.trigger.engaged(float(np.hypot(*err)), self._engaged)
        if not self._engaged:
            return None
        plan = controller.plan
        t = controller.time(controller.k)
        nxt = plan.index_at(t) + 1
        if nxt >= len(plan) or nxt < 2:
            return None
        t_remaining = plan[nxt].t_begin - t
        if t_remaining < self.freeze:
            return None
        request = step_offset(err, t_remaining, plan[nxt].double_support, controller.lipm.omega)
        adj = distribute(plan, nxt, (float(request[0]), float(request[1])), self.limits, horizon=1,
                         nominal=self._nominal)
        if adj.applied_total == (0.0, 0.0):
            return None
        new_plan = adj.apply(plan)
        k = controller.k
        new_ref = controller._reference(new_plan)
        controller.apply(Modification(frame=k, shift=new_ref[k:] - controller.ref[k:], plan=new_plan,
                                      requested=np.asarray(request)))
        self._dcm = None
        rec = self.steps.setdefault(nxt, {"requested": np.zeros(2), "applied": np.zeros(2), "ticks": 0})
        rec["requested"] = rec["requested"] + np.asarray(request)
        rec["applied"] = rec["applied"] + np.asarray(adj.applied_total)
        rec["ticks"] += 1
        return None
