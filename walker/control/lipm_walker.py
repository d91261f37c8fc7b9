"""The walker in the LIPM: observer -> balance strategy -> pattern law, one tick per frame, on a plan it owns.

This is the half of the walker that plans the LIPM body's motion from its measurements; the whole-body walker
(:mod:`walker.control.walking_controller`) wraps it with the state estimation before and the body targets, IK and
servos after; the 3D-LIPM plant (:mod:`walker.plant.lipm`, ``sim.plant = "lipm"``) closes it on the pendulum
itself. One frame k:

1. the observer's correction from the LIPM body's measured CoM and ZMP (eq. 14 with delay compensation,
   :class:`walker.lipm.Observer`; the whole robot's measurements are converted with the feet point masses,
   :mod:`walker.control.body_model`);
2. the balance strategy reads a :class:`~walker.balance.api.BalanceView` and may return a plan change, which is
   applied to the pattern (reference ZMP, feet, feet terms: :meth:`walker.control.pattern.Pattern.apply`);
3. the pattern law: the preview law (eq. 6) on the LIPM body's reference window, or a strategy that replaces it
   (the MPC); the observer advances with its u(k).

The order of 2 and 3 is the paper's (eq. 15): the error e(T) enters the state of frame T + 1, and the lunge must
first reach u(T + 1). With a measurement delay, T = k - 1 and the strategy decides before u(k); without, T = k and
it decides after u(k).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from walker.balance.api import BalanceStrategy, BalanceView, PatternLaw, PlanChange, frozen_array
from walker.control.config import WalkerConfig
from walker.control.pattern import Pattern
from walker.control.preview_law import PreviewLaw
from walker.errors import ConfigError, DivergenceError
from walker.frozen import frozen_result, make
from walker.gait import FootstepPlan
from walker.lipm import Correction, LipmParams, Observer, observer_gain, preview_gains


@frozen_result  # built by LipmWalker.plan_frame
@dataclass(frozen=True)
class LipmTick:
    """What one frame planned: u(k), the next state, the reference ZMP of this frame, the correction."""

    u: np.ndarray  # [m/s] (2,)
    x_next: np.ndarray  # (3, 2) x_hat(k + 1) of the LIPM body
    reference: np.ndarray  # [m] (2,) the whole robot's reference ZMP of frame k (or the pattern law's plan)
    correction: Correction


class LipmWalker:
    """Observer, strategy and pattern law on a pattern (module docstring).

    Args:
        plan: the footstep plan (times on the pattern's clock).
        config: the walker's settings.
        mass: [kg] the robot's mass.
        com: [m] (2,) the whole robot's CoM at rest at the start.
        balance: a strategy beside the preview law, a pattern law instead of it, or None.
        t0: [s] the pattern's time of frame 0.
    """

    def __init__(
        self,
        plan: FootstepPlan,
        config: WalkerConfig,
        mass: float,
        com: np.ndarray,
        balance: BalanceStrategy | PatternLaw | None = None,
        t0: float = 0.0,
    ) -> None:
        self.law: PatternLaw | None = balance if isinstance(balance, PatternLaw) else None
        self.strategy: BalanceStrategy | None = None
        if balance is not None and self.law is None:
            if not isinstance(balance, BalanceStrategy):
                raise ConfigError(f"balance must be a balance strategy or a pattern law, got {type(balance).__name__}")
            self.strategy = balance
        if self.law is not None and config.early_transfer:
            raise ConfigError(
                f"walker.early_transfer = true applies to the preview controller; the {self.law.name} plans its own "
                "weight transfer: set walker.early_transfer = false"
            )
        self.config, self.dt = config, config.control_dt
        self.lipm = LipmParams(dt=config.control_dt, com_height=config.com_height, gravity=config.gravity)
        self.gains = preview_gains(self.lipm, config.preview_weights)
        self.pattern = Pattern(plan, config, mass, t0)
        c_body = self.pattern.body.body_com(np.asarray(com)[:2], self.pattern.feet_at(0))
        x0 = np.array([c_body, [0.0, 0.0], c_body])  # at rest with the ZMP under the CoM
        self.delay = config.sensor_delay_frames + config.servo_delay_frames
        self.observer = Observer(self.lipm, observer_gain(self.lipm, config.observer_weights), self.delay, x0)
        self.preview = PreviewLaw(self.gains, x0, self.pattern.window(0)[0])
        self.k = 0
        self.step_shift = np.zeros(2)  # [m] the reference shift the strategy has made so far

    @property
    def plan(self) -> FootstepPlan:
        return self.pattern.plan

    @property
    def x_hat(self) -> np.ndarray:
        """The observer's current state x_hat(k) (3, 2): rows (c, dc/dt, p), columns (x, y) of the LIPM body."""
        return self.observer.x_hat

    def correct(self, com: np.ndarray | None, zmp: np.ndarray | None, t: float) -> Correction:
        """Step 1: the correction from the whole robot's measured CoM and ZMP (2,) of time ``t`` [s] (None: a
        frame without a measurement, the observer predicts)."""
        if com is None or zmp is None or not self.config.observer_feedback:
            return self.observer.predict()
        p = self.pattern
        j = p.frame(t)
        D, S = p.terms_at(j)
        body = p.body
        return self.observer.correct(self.observer.error(body.body_com(com, p.feet_at(j)), body.body_zmp(zmp, D, S)))

    def view(self, correction: Correction, estimate: object = None) -> BalanceView:
        """The read-only view of this frame a strategy gets."""
        p = self.pattern
        return BalanceView(
            k=self.k,
            t0=p.t0,
            dt=self.dt,
            delay=self.delay,
            gains=self.gains,
            plan=p.plan,
            nominal=p.nominal,
            reference=frozen_array(p.ref),
            window=frozen_array(p.window(self.k)),
            x_hat=frozen_array(self.observer.x_hat.copy()),
            correction=correction,
            landed=p.feet.landed,
            estimate=estimate,
            response=lambda change: self._response(change, correction.T + 1),
        )

    def _response(self, change: PlanChange, frame: int) -> np.ndarray:
        """What applying ``change`` at this frame would add to the LIPM's window of ``frame`` (on a copy)."""
        trial = copy.deepcopy(self.pattern)
        trial.apply(change, self.k)
        return trial.window(frame) - self.pattern.window(frame)

    def _apply(self, change: PlanChange | None) -> None:
        if change is not None:
            self.step_shift = self.step_shift + self.pattern.apply(change, self.k)

    def plan_frame(self, correction: Correction, estimate: object = None) -> LipmTick:
        """Steps 2 and 3 of frame k after :meth:`correct`; moves on to frame k + 1."""
        k, pattern = self.k, self.pattern
        decide_first = self.strategy is not None and correction.T < k
        if decide_first:
            self._apply(self.strategy.decide(self.view(correction, estimate)))  # type: ignore[union-attr]
        if self.law is None:
            u = self.preview.control(self.observer.x_hat, pattern.window(k))
            reference = pattern.ref[min(k, len(pattern.ref) - 1)]
        else:
            u, change = self.law.control(self.view(correction, estimate))
            self._apply(change)
            planned = self.law.reference_now()
            reference = self.observer.x_hat[2] if planned is None else planned
        if self.strategy is not None and not decide_first:  # without a delay: after u(k) (eq. 15)
            self._apply(self.strategy.decide(self.view(correction, estimate)))
        x_next = self.observer.advance(u)
        if not math.isfinite(float(x_next.sum())):  # NaN or inf anywhere: the sum is not finite
            raise DivergenceError(
                f"the observer's LIPM state went non-finite at frame {k} (t = {pattern.time(k):.3f} s): "
                f"x_hat(k + 1) = {x_next.tolist()} (rows c, dc/dt, p; columns x, y)"
            )
        self.k += 1
        reference = np.array(reference, dtype=float)
        return make(LipmTick, {"u": u, "x_next": x_next, "reference": reference, "correction": correction})
