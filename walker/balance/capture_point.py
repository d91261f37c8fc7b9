"""Closed-form capture-point (DCM) step adjustment, in the style of IHMC's and hrpsys' step correction.

Derivation (per plane, LIPM, ``omega = sqrt(g / z_c)``, DCM ``xi = c + c'/omega``, ``xi' = omega (xi - p)``).
Let ``xi_ref`` be the bounded DCM of the walker's reference ZMP ``p_ref`` (:func:`walker.balance.dcm.reference_dcm`)
and ``e = xi - xi_ref`` the DCM error at time ``t``.
While the ZMP follows its reference (``p = p_ref``), ``e' = omega e``: the error grows as
``e(t + tau) = e exp(omega tau)``. Footstep ``n`` (the next to land) begins its support at
``t_n = t + T`` (``T`` = time remaining in the current step); there its double support of length ``d``
ramps the ZMP linearly onto it. Moving footstep ``n`` and all later ones by ``delta`` changes the
reference ZMP by ``delta * r(s - t_n)`` with the ramp ``r`` (0 -> 1 over ``d``), and the reference DCM at
``t_n`` by ``delta * kappa`` with::

    kappa(d) = omega * integral_0^inf exp(-omega s) r(s) ds = (1 - exp(-omega d)) / (omega d)  (-> 1, d -> 0)

The error is cancelled, i.e. the motion becomes exactly the reference motion translated by ``delta``, when
``delta * kappa = e exp(omega T)``::

    delta = e * exp(omega T) / kappa(d)                                                           (CP-1)

"The DCM error scaled by exp(-omega T)" is the same relation read the other way: a footstep offset
``delta`` acts on the current DCM with weight ``kappa * exp(-omega T)``, so the offset needed to absorb a
current error ``e`` is ``e`` times the inverse, ``exp(+omega T) / kappa``. It grows quickly with ``T``: a
push early in a long step needs a large step, which the limits then clip.

After (CP-1) is applied, the reference DCM of the adjusted plan at ``t`` equals the measured DCM, so the
error seen at the next tick is zero: evaluating ``xi_ref`` from the *current* plan every tick makes the
tick-by-tick update incremental and free of double counting. Only the next footstep is adjusted
(:func:`walker.balance.limits.distribute` with ``horizon=1``, limits cumulative w.r.t. the nominal plan):
what the limits clip (``max_dx``, ``max_dy``, no crossing) is reported as unapplied, and the error that
remains is re-measured and corrected by the following footstep once that one is next. Carrying the clipped
displacement to later footsteps within the tick, as the one-shot lunge does, over-corrects under per-tick
feedback: a later footstep acts on the current DCM with weight ``exp(-omega (T + T_step))`` only, so the
re-measured error hardly shrinks and the carries pile up to the limit of every later footstep (on the
LIPM, sidesteps of decimetres for pushes the ankles absorb alone: docs/baselines.md). Close to touch-down
(``T < freeze_before_touchdown``) the swing foot is no longer moved.

Assumption and limitation: (CP-1) is exact for a ZMP that tracks the plan's reference; a controller that
moves the ZMP to fight the error (ankle strategy, preview controller) makes it conservative.

**On the walker** (:class:`CapturePointStrategy`). Each tick the DCM is compared with the DCM of the walker's own
reference ZMP; above the trigger threshold the next footstep moves by CP-1 within the kinematic limits, and the
reference ZMP follows the moved footsteps (the new plan's reference from this frame on, so it never jumps). One
event moves the footstep that was next when it engaged, until it lands or the error falls below the release; the
footstep after it gets no event (refractory), and a per-axis dead band of the release size keeps the walking
noise from being amplified by exp(omega T).

Which DCM (``signal``):

* ``"measured"`` (default): xi_m = c_m + c_m' / omega from the state estimator (measured CoM and its filtered
  velocity) of the sensor record, ``d = sensor_delay_frames`` old; its error against xi_ref(k - d) is
  propagated to now with the open-loop growth exp(omega d dt).
* ``"observer"``: the DCM of the observer-corrected model state x_hat(k). Why it is not the default: the
  preview controller answers a push by moving the model's ZMP beyond the CoM (the model's ZMP is not bounded
  by the real foot), so x_hat's DCM swings to the side *opposite* to the push within a fraction of a second and
  CP-1 then moves the foot the wrong way (measured: docs/baselines.md).

Threshold: the measured DCM error of unpushed walking (the walker's ordinary tracking error and the velocity
estimate's noise) sets the floor of the trigger (``balance.capture_point.threshold``, docs/baselines.md); CP-1
multiplies an error by exp(omega T), hundreds of times with 1 s steps, so a trigger inside that band moves every
step to its limit and the walk falls unpushed.

Why the defaults are what they are (the runs behind them): docs/baselines.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from walker.balance.api import BalanceView, PlanChange
from walker.balance.dcm import reference_dcm
from walker.balance.limits import StepLimits, TriggerThreshold, distribute, footstep_events
from walker.errors import check_choice, check_range

SIGNALS = ("measured", "observer")


@dataclass(frozen=True)
class CapturePointParams:
    """The ``[balance.capture_point]`` table."""

    threshold: float = 0.025  # [m] trigger on the DCM error |xi - xi_ref|
    release: float = 0.015  # [m] ... and release below this
    signal: str = "measured"  # "measured" (the estimator's CoM and velocity) or "observer" (x_hat) DCM
    gain: float = 1.0  # [-] share of the CP-1 offset applied (1 = exact for a ZMP that follows its reference)

    def __post_init__(self) -> None:
        check_range("balance.capture_point.threshold", self.threshold, 0.0, 0.5, unit="m")
        check_range("balance.capture_point.release", self.release, 0.0, self.threshold, unit="m")
        check_choice("balance.capture_point.signal", self.signal, SIGNALS)
        check_range("balance.capture_point.gain", self.gain, 0.0, 2.0)


def ramp_gain(omega: float, double_support: float) -> float:
    """kappa(d) = (1 - exp(-omega d)) / (omega d): weight of a ZMP shift ramped in over ``d`` on the DCM."""
    x = omega * double_support
    if x < 1e-6:
        return 1.0 - x / 2.0  # series; avoids 0/0 at d = 0
    return -math.expm1(-x) / x


def step_offset(dcm_error: np.ndarray, time_remaining: float, double_support: float, omega: float) -> np.ndarray:
    """[m] footstep offset (CP-1) that cancels ``dcm_error`` [m] when footstep support starts in ``T``."""
    check_range("step_offset.time_remaining", time_remaining, lo=0.0, unit="s")
    return np.asarray(dcm_error, dtype=float) * math.exp(omega * time_remaining) / ramp_gain(omega, double_support)


class CapturePointStrategy:
    """Capture-point step adjustment as a balance strategy of the walker (module docstring)."""

    name = "capture_point"

    def __init__(self, params: CapturePointParams | None = None, limits: StepLimits | None = None) -> None:
        self.params = params or CapturePointParams()
        self.limits = limits or StepLimits()
        self.trigger = TriggerThreshold(on=self.params.threshold, off=self.params.release)
        self._engaged = False
        self._event_step: int | None = None  # footstep the current (or last) event adjusts
        self._dcm: np.ndarray | None = None  # reference DCM per frame, of the reference _dcm_of
        self._dcm_of: Any = None
        self.steps: dict[int, dict[str, Any]] = {}

    @property
    def events(self) -> list[dict[str, Any]]:
        return footstep_events(self.steps)

    def dcm_error(self, view: BalanceView) -> np.ndarray:
        """[m] (2,) the DCM error (x, y) this tick compares with the trigger (module docstring, ``signal``)."""
        omega = view.omega
        if self._dcm is None or self._dcm_of is not view.plan:
            self._dcm = reference_dcm(np.asarray(view.reference), omega, view.dt)
            self._dcm_of = view.plan
        est = view.estimate
        if self.params.signal == "measured" and est is not None:
            k = min(max(view.k - view.delay, 0), len(self._dcm) - 1)
            xi = est.com[:2] + est.com_velocity[:2] / omega
            return (xi - self._dcm[k]) * math.exp(omega * view.delay * view.dt)
        x = view.x_hat
        return x[0] + x[1] / omega - self._dcm[min(view.k, len(self._dcm) - 1)]

    def decide(self, view: BalanceView) -> PlanChange | None:
        if not view.correction.measured:
            return None
        err = self.dcm_error(view)
        was = self._engaged
        self._engaged = self.trigger.engaged(float(np.hypot(*err)), was)
        if not self._engaged:
            return None
        plan, t = view.plan, view.time
        nxt = plan.index_at(t) + 1
        if not was:
            if self._event_step is not None and nxt < self._event_step + 2:  # refractory (module docstring)
                self._engaged = False
                return None
            self._event_step = nxt
        if nxt != self._event_step:
            self._engaged = False
            return None
        if nxt >= len(plan) or nxt < 2:
            return None
        t_remaining = plan[nxt].t_begin - t
        if t_remaining < self.limits.freeze_before_touchdown:
            return None
        band = self.trigger.release  # per-axis dead band: ordinary walking's error is not amplified
        err = np.sign(err) * np.maximum(np.abs(err) - band, 0.0)
        request = self.params.gain * step_offset(err, t_remaining, plan[nxt].double_support, view.omega)
        request_xy = (float(request[0]), float(request[1]))
        adj = distribute(plan, nxt, request_xy, self.limits, horizon=1, nominal=view.nominal)
        if adj.applied_total == (0.0, 0.0):
            return None
        rec = self.steps.setdefault(nxt, {"requested": np.zeros(2), "applied": np.zeros(2), "ticks": 0})
        rec["requested"] = rec["requested"] + np.asarray(request)
        rec["applied"] = rec["applied"] + np.asarray(adj.applied_total)
        rec["ticks"] += 1
        return PlanChange(adj.apply(plan), frame=view.k, requested=np.asarray(request))
