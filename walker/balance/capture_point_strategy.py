"""The capture-point baseline driving the MuJoCo walker (the paper's lunge's closest peer).

Each tick the measured DCM is compared with the DCM of the walker's own reference ZMP, the bounded solution of
xi' = omega (xi - p_ref) evaluated backwards over the reference array (exact for a ZMP constant over each
frame): xi_ref(k) = exp(-omega dt) xi_ref(k + 1) + (1 - exp(-omega dt)) p_ref(k). Above the trigger threshold
the next footstep moves by the error propagated to its landing, delta = e exp(omega T) / kappa(d) (CP-1 of
:mod:`walker.balance.capture_point`), within the same kinematic limits as the lunge; the reference ZMP is then
regenerated from the moved footsteps (the ZMP path of the new plan, unchanged up to the current frame, so it
never jumps), so it stays the plan's own reference.

Which DCM (``signal``):

* ``"measured"`` (default): xi_m = c_m + c_m' / omega from the state estimator (measured CoM and its filtered
  velocity) of the sensor record, ``d = sensor_delay_frames`` old; its error against xi_ref(k - d) is
  propagated to now with the open-loop growth exp(omega d dt).
* ``"observer"``: the DCM of the observer-corrected model state x_hat(k). Why it is not the default: the
  preview controller answers a push by moving the model's ZMP beyond the CoM (the model's ZMP is not bounded
  by the real foot), so x_hat's DCM swings to the side *opposite* to the push within ~0.1 s (paper walk,
  0.8 N s to the right at 40 % of a left single support: measured DCM error -2.5 cm, x_hat's +1.4 cm at
  0.2 s) and CP-1 then moved the foot the wrong way (largest survived push 0.62 N s, without the strategy
  1.12 N s).

Threshold: the measured DCM error of the unpushed paper walk reaches 2.0 cm (p99 1.6 cm, median 7 mm: the
walker's ordinary tracking error and the velocity estimate's noise), so the trigger (``balance.dcm_threshold``)
must sit above it; CP-1 multiplies an error by up to exp(omega T) ~ 460 with 1 s steps, so a trigger inside
that band moves every step to its limit and the walk falls unpushed.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.signal import lfilter

from walker.balance.capture_point import step_offset
from walker.balance.limits import StepLimits, TriggerThreshold, distribute, footstep_events
from walker.errors import check_choice, check_range

SIGNALS = ("measured", "observer")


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

    def __init__(
        self,
        limits: StepLimits,
        trigger: TriggerThreshold,
        freeze_before_touchdown: float = 0.05,
        signal: str = "measured",
        gain: float = 1.0,
    ) -> None:
        check_choice("capture_point signal", signal, SIGNALS)
        self.gain = float(check_range("capture_point gain", gain, 0.0, 2.0))
        self.limits, self.trigger, self.freeze, self.signal = limits, trigger, float(freeze_before_touchdown), signal
        self._engaged = False
        self._event_step: int | None = None  # footstep the current (or last) event adjusts
        self._nominal: Any = None
        self._dcm: list[list[float]] | None = None  # reference DCM per frame, of the plan _dcm_of
        self._dcm_of: int | None = None
        self.steps: dict[int, dict[str, Any]] = {}

    @property
    def events(self) -> list[dict[str, Any]]:
        return footstep_events(self.steps)

    def dcm_error(self, controller: Any) -> np.ndarray:
        """[m] (2,) the DCM error (x, y) this tick compares with the trigger (module docstring, ``signal``)."""
        return np.array(self._dcm_error(controller))

    def _dcm_error(self, controller: Any) -> tuple[float, float]:
        # plain floats, every tick: the same operations as numpy's element-wise ones, without its temporaries
        omega = controller.lipm.omega
        if self._dcm is None or self._dcm_of != id(controller.plan):
            self._dcm = reference_dcm(controller.ref, omega, controller.dt).tolist()  # rows [x, y]
            self._dcm_of = id(controller.plan)
        est = getattr(controller, "estimate", None)
        if self.signal == "measured" and est is not None:
            d = int(controller.delay)
            k = min(max(controller.k - d, 0), len(self._dcm) - 1)
            (cx, cy), (vx, vy) = est.com.tolist()[:2], est.com_velocity.tolist()[:2]
            rx, ry = self._dcm[k]
            growth = math.exp(omega * d * controller.dt)
            return (cx + vx / omega - rx) * growth, (cy + vy / omega - ry) * growth
        (cx, cy), (vx, vy) = controller.x_hat[:2].tolist()
        rx, ry = self._dcm[min(controller.k, len(self._dcm) - 1)]
        return cx + vx / omega - rx, cy + vy / omega - ry

    def update(self, controller: Any, T: int, e_now: np.ndarray, delta: np.ndarray) -> None:
        from walker.control.walking_controller import Modification

        if self._nominal is None:
            self._nominal = controller.plan
        err_x, err_y = self._dcm_error(controller)
        was = self._engaged
        self._engaged = self.trigger.engaged(math.hypot(err_x, err_y), was)
        if not self._engaged:
            return None
        plan = controller.plan
        t = controller.time(controller.k)
        nxt = plan.index_at(t) + 1
        if not was:
            if self._event_step is not None and nxt < self._event_step + 2:  # refractory: see below
                self._engaged = False
                return None
            self._event_step = nxt
        if nxt != self._event_step:
            # event window (as the lunge's): one event moves the footstep that was next when it engaged, until
            # it lands or the error falls below the release; the footstep after it gets no event (refractory).
            # Why: CP-1 assumes the ZMP follows the reference, but the preview controller fights the error too,
            # and the measured DCM swings to the other side 0.2-0.5 s after a push (by 4-5 cm). Re-correcting the
            # same footstep reversed it (1 N s forward: +5 cm, then -5 cm); correcting the swing with the next
            # footstep made the walker fall at 0.9 N s lateral (paper walk), where it survives 0.94 N s with
            # the refractory footstep (and 2.0 instead of 1.25 N s forward at 0.5 s steps)
            self._engaged = False
            return None
        if nxt >= len(plan) or nxt < 2:
            return None
        t_remaining = plan[nxt].t_begin - t
        if t_remaining < self.freeze:
            return None
        # per-axis dead band of the release size: the part of the error that ordinary walking produces is not
        # amplified by exp(omega T) (a lateral push otherwise moved the next step 5-9 cm forward on x noise)
        band = self.trigger.release
        err = np.array([err_x, err_y])
        err = np.sign(err) * np.maximum(np.abs(err) - band, 0.0)
        request = self.gain * step_offset(err, t_remaining, plan[nxt].double_support, controller.lipm.omega)
        adj = distribute(
            plan, nxt, (float(request[0]), float(request[1])), self.limits, horizon=1, nominal=self._nominal
        )
        if adj.applied_total == (0.0, 0.0):
            return None
        new_plan = adj.apply(plan)
        k = controller.k
        new_ref = controller._reference(new_plan)
        controller.apply(
            Modification(frame=k, shift=new_ref[k:] - controller.ref[k:], plan=new_plan, requested=np.asarray(request))
        )
        self._dcm = None
        rec = self.steps.setdefault(nxt, {"requested": np.zeros(2), "applied": np.zeros(2), "ticks": 0})
        rec["requested"] = rec["requested"] + np.asarray(request)
        rec["applied"] = rec["applied"] + np.asarray(adj.applied_total)
        rec["ticks"] += 1
        return None
