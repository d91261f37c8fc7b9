"""Closed-form capture-point (DCM) step adjustment, in the style of IHMC's and hrpsys' step correction.

Derivation (per plane, LIPM, ``omega = sqrt(g / z_c)``, DCM ``xi = c + c'/omega``, ``xi' = omega (xi - p)``).
Let ``xi_ref`` be the bounded DCM of the current plan's reference ZMP ``p_ref``
(:class:`walker.balance.dcm.DcmReference`) and ``e = xi - xi_ref`` the measured DCM error at time ``t``.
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

The issue's "DCM error scaled by exp(-omega T)" is the same relation read the other way: a footstep offset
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
LIPM, a 26 cm sidestep for a push the ankles absorb alone). Close to touch-down
(``T < freeze_before_touchdown``) the swing foot is no longer moved.

Assumption and limitation: (CP-1) is exact for a ZMP that tracks the plan's reference; a controller that
moves the ZMP to fight the error (ankle strategy, preview controller) makes it conservative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from walker.balance.base import LipmEstimate
from walker.balance.dcm import DcmReference
from walker.balance.limits import StepAdjustment, StepLimits, TriggerThreshold, distribute
from walker.errors import check_range
from walker.gait.footsteps import FootstepPlan


@dataclass(frozen=True)
class CapturePointParams:
    """Parameters of the capture-point step adjustment."""

    com_height: float = 0.26  # [m] LIPM height z_c
    gravity: float = 9.81  # [m/s^2]
    limits: StepLimits = field(default_factory=StepLimits)
    trigger: TriggerThreshold = field(default_factory=lambda: TriggerThreshold(on=0.01, off=0.005))  # [m]
    freeze_before_touchdown: float = 0.05  # [s] no more change of the swing foot this close to landing
    double_support_correction: bool = True  # divide by kappa(d) (exact for the plan's linear DS ramp)

    def __post_init__(self) -> None:
        check_range("CapturePointParams.com_height", self.com_height, lo=0.0, lo_open=True, unit="m")
        check_range("CapturePointParams.gravity", self.gravity, lo=0.0, lo_open=True, unit="m/s^2")
        check_range("CapturePointParams.freeze_before_touchdown", self.freeze_before_touchdown, lo=0.0, unit="s")

    @property
    def omega(self) -> float:
        """[1/s] LIPM natural frequency sqrt(g / z_c)."""
        return math.sqrt(self.gravity / self.com_height)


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


class CapturePointAdjuster:
    """The ``capture_point`` strategy: move the next footstep by the DCM error propagated to its landing."""

    name = "capture_point"

    def __init__(self, params: CapturePointParams | None = None) -> None:
        self.params = params or CapturePointParams()
        self._engaged = False
        self._ref: DcmReference | None = None

    def reset(self) -> None:
        self._engaged = False
        self._ref = None

    def reference(self, plan: FootstepPlan) -> DcmReference:
        """DCM reference of ``plan``, rebuilt only when the plan changes."""
        if self._ref is None or self._ref.plan is not plan:
            self._ref = DcmReference(plan, self.params.omega)
        return self._ref

    def dcm_error(self, est: LipmEstimate, plan: FootstepPlan) -> np.ndarray:
        """[m] measured minus reference DCM at ``est.t``."""
        return est.dcm(self.params.omega) - self.reference(plan).dcm(est.t)

    def adjust(self, est: LipmEstimate, plan: FootstepPlan, nominal: FootstepPlan) -> StepAdjustment | None:
        p = self.params
        err = self.dcm_error(est, plan)
        self._engaged = p.trigger.engaged(float(np.hypot(*err)), self._engaged)
        nxt = plan.index_at(est.t) + 1
        if not self._engaged or nxt >= len(plan):
            return None
        t_remaining = plan[nxt].t_begin - est.t
        if t_remaining < p.freeze_before_touchdown:
            return None
        ds = plan[nxt].double_support if p.double_support_correction else 0.0
        request = step_offset(err, t_remaining, ds, p.omega)
        return distribute(plan, nxt, (float(request[0]), float(request[1])), p.limits, horizon=1, nominal=nominal)
