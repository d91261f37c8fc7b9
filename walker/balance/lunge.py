"""The paper's lunge, online: the observer's correction e triggers S(t, e) = G_e(t) e on the next footsteps.

A lunge engages when the measured CoM error exceeds the trigger threshold ("lunges only for larger
disturbances", paper section 4) and stays engaged until that error falls below the release threshold or the
first lunge footstep lands, whichever comes first; a new one needs the error to have fallen below the release
first. While engaged, every tick's observer correction e(T) that enters x_hat(T + 1), less its slow bias in
normal walking (the robot never follows the commanded CoM exactly, so the corrections are never zero), is
split over the next ``len(ratios)`` footsteps still reachable (landing at least three frames ahead, at most
``max_lookahead`` frames ahead, and not about to touch down), with weights ``ratios`` (paper end of section 3),
by :class:`walker.lipm.LungePlanner`. A share m for a lunge at frame F shifts the reference ZMP by m from F on (eqs.
17-19) and moves the footstep landing at F, and all later ones, by m. The kinematic limits of the legs
(:func:`walker.balance.limits.distribute`: largest change per step, reach, no crossing of the feet) clip what a
footstep can take and carry the remainder to the next ``carry_steps`` footsteps (objective 6; 0 drops it, which
with ``walker.early_transfer`` survives a few more pushes: the remainder was sized by G_e(t) for the lunge
footstep's landing, not the next one's, and a correction still needed then re-engages the lunge; README, "Which
sizing survives most"); the reference shift follows what the footsteps really took, so reference and feet stay
together. The swing foot in the air is retargeted
smoothly by the walker (:meth:`walker.gait.FeetTrajectory.replan`).

**What the stance foot absorbs** (``stance_share``, opt-in; the default is the paper's sizing). The LIPM of eq. 31
has no sole edges, so the paper's G_e(t) e steps all of a disturbance. The robot's ZMP may also leave the reference
up to the stance sole's edge until the lunge footstep lands, and by xi' = omega (xi - p) that alone absorbs a DCM
error up to b = d_edge (1 - exp(-omega t_left)) towards each edge (:func:`stance_absorbable`). The lunge steps only
the rest: per axis of the stance sole, the DCM of the engagement's corrections X passes a dead zone [-b-, b+], and
each tick steps the share of its correction that the dead zone's output S(X) grows by, so the engagement's lunges
add up to S(X) (by linearity, eqs. 24-25). Why: sagittally a Nao sole reaches 8 cm ahead of a reference 1-2 cm in
front of the ankle, laterally towards the swing foot only 1-2 cm; at 0.5 s steps, 40 % into a single support, b
predicts the walker's own limits without a lunge (about 6 cm of DCM, 2.0 N s, forward; 1 cm, 0.5 N s, towards the
swing side: measured 2.06 and 0.50 N s). Sized by the LIPM alone, the lunge moved the swinging foot 7 cm forward in
the last 0.15 s of its swing for a 2.06 N s push the toe absorbs; the foot hit the ground early, 5 cm short of where
the walker froze its target, the estimate anchored on that target was off by 2-5 cm and the walker fell (and the 4
mm trigger, which fired on walking noise at 0.5 s steps before the estimator filtered the IMU's orientation, moved
footsteps by up to 3 cm without a push; that noise stays inside b). Why not the default: at 0.5 s steps it also lost
survived impulse to the paper's sizing towards the stance side and backwards, and the section-4 demo then needs two
steps, as the walker alone (README, "Balance strategies"); ``stance_share = False`` is the paper's sizing.
``stance_share_axes = "sagittal"`` keeps the dead zone on the sole's long axis only and steps the whole lateral DCM,
as the paper does: towards the swing side the sole has 1-2 cm to offer, and there a step is the answer.

``trigger_on = "deviation"`` reads the same corrections differently. The bias-free corrections accumulate into
the deviation D = (dI, dc, dc/dt, dp) that the preview controller carries but has not been compensated by a lunge,
propagated one frame per tick by the controller's closed loop (:func:`walker.lipm.lunge.deviation_matrix`,
exact by linearity); the lunge engages when the DCM of D, |dc + dc'/omega|, exceeds ``deviation_trigger``, and
its first tick steps the whole of D (eq. 15 for a deferred deviation, with the integral's term:
``lunge_gain_profile(..., integral=True)``). While engaged, each new correction is stepped as it comes (or, with
``once``, accumulates for the next footstep); the lunge ends when its footstep lands. Small corrections of normal
walking decay in D instead of moving footsteps, so quiet walking is that of the walker without lunges.

**Pushes towards the swing side at 0.5 s steps** fail with any sizing for a reason outside the lunge: the push rolls
the robot onto its swing foot about 0.1 s before the planned landing, and while the reference ZMP holds the stance
sole the walker shoves itself back over the landed sole's outer edge (README, "Why the lunge fell at 0.5 s steps
laterally"). ``walker.early_transfer`` starts the weight transfer at the touch-down; with it a lunge is the best
strategy laterally at 0.5 s steps in the baselines and within 4 % of the capture point on the same walker at 1 s
steps (results/baselines.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from walker.balance.limits import StepLimits, TriggerThreshold, distribute, footstep_events
from walker.balance.mpc_qp import SoleRectangle
from walker.errors import ConfigError, check_choice, check_range
from walker.lipm import Lunge
from walker.lipm.lunge import T_MIN, GainProfile, LungePlanner, Variant, deviation_matrix


@dataclass(frozen=True)
class LungeParams:
    ratios: tuple[float, ...] = (1.0,)  # split of each correction over the next len(ratios) footsteps
    trigger: TriggerThreshold = field(default_factory=lambda: TriggerThreshold(on=0.004, off=0.002))  # [m] CoM
    limits: StepLimits = field(default_factory=StepLimits)
    variant: Variant = "paper"  # "paper" (eq. 31) or "no_identity" (zero ZMP deviation at T + 2)
    freeze_before_touchdown: float = 0.05  # [s] a swing this close to landing is no longer moved
    max_lookahead: int = 40  # [frames] lunge only on footsteps landing at most this far ahead: G_e(t) grows like
    # exp(omega t dt) (x10 at 40 frames, x36 at 60 for a Nao), so a farther footstep would need an absurd shift
    carry_steps: int = 1  # footsteps after the lunge step that may take what the limits clip
    fraction: float = 1.0  # share of each correction turned into lunges; the preview controller balances the rest
    # (by linearity, eqs. 24-25: the remainder is a share with no lunge). 1 is the paper: the whole error is stepped
    shape: str = "step"  # "step": p^m jumps by m at the landing (eqs. 17-18, LungePlanner), the paper's; "ramp":
    # p^m rises to m over the lunge step's double support, as the walker's reference does when a footstep moves;
    # eq. 15 holds for both (lunge_gain_profile). The step gave the smaller ZMP error integral on most pushes of
    # the lunge-shape sweeps (README, "The section-4 claim over a sweep")
    end_at_landing: bool = True  # an engaged lunge ends when its first footstep lands (else: when the error
    # falls below the release threshold)
    bias_time_constant: float = 1.0  # [s] the observer's corrections have a bias in normal walking (the robot
    # never follows the commanded CoM exactly); a low-pass of them with this time constant, frozen while a lunge
    # is engaged, is subtracted so that only the disturbance is turned into a lunge (0 disables)

    trigger_on: str = "correction"  # "deviation": accumulate the (bias-free) corrections into the deviation the
    # preview controller has not yet compensated (walker.lipm.lunge.deviation_matrix) and engage when its DCM
    # exceeds ``deviation_trigger``; the first lunge steps the whole accumulated deviation. "correction": the
    # literal reading, engage while the measured CoM error |delta| exceeds ``trigger``, lunging only the
    # corrections of the engaged ticks
    deviation_trigger: TriggerThreshold = field(default_factory=lambda: TriggerThreshold(on=0.01))  # [m] on
    # |dc + dc'/omega| of the accumulated deviation (no release: an engaged lunge ends when its footstep lands)
    once: bool = False  # trigger_on = "deviation": one lunge per footstep, decided when the trigger fires; later
    # corrections accumulate and may trigger the next footstep's (else every engaged tick's correction is stepped)
    stance_share: bool = False  # True: step only the part of the disturbance's DCM that the stance foot's ZMP
    # cannot absorb before the lunge footstep lands (:func:`stance_absorbable`); False steps all of it, the
    # paper's LIPM, whose ZMP has no sole edge
    sole: SoleRectangle = field(default_factory=SoleRectangle)  # the stance sole the ZMP may use (its margin too)
    stance_share_axes: str = "both"  # the stance sole's axes the dead zone applies to: "both", or "sagittal" (its
    # x axis only; the lateral step is then the paper's): from the reference the sole reaches about 8 cm forward but
    # only 1-2 cm towards the swing side, so the ankle has centimetres to work with sagittally, little sideways

    def __post_init__(self) -> None:
        check_range("lunge max_lookahead", self.max_lookahead, T_MIN, 1000, unit="frames")
        check_range("lunge carry_steps", self.carry_steps, 0, 10)
        check_range("lunge bias_time_constant", self.bias_time_constant, 0.0, 100.0, unit="s")
        if not self.ratios or abs(sum(self.ratios) - 1.0) > 1e-9 or min(self.ratios) < 0:
            raise ConfigError(f"lunge ratios = {list(self.ratios)} must be non-negative and sum to 1")
        check_choice("lunge variant", self.variant, ("paper", "no_identity"))
        check_choice("lunge shape", self.shape, ("step", "ramp"))
        check_range("lunge fraction", self.fraction, 0.0, 1.0, lo_open=True)
        check_range("lunge freeze_before_touchdown", self.freeze_before_touchdown, 0.0, 1.0, unit="s")
        check_choice("lunge trigger_on", self.trigger_on, ("deviation", "correction"))
        check_choice("lunge stance_share_axes", self.stance_share_axes, ("both", "sagittal"))


class LungeStrategy:
    """The balance hook of :class:`walker.control.WalkingController` for the paper's lunge."""

    name = "lunge"

    def __init__(self, params: LungeParams | None = None) -> None:
        self.params = params or LungeParams()
        self._engaged = False
        self._armed = True  # a new lunge may start (after the last one's error has fallen below the release)
        self._window_end: float | None = None  # [s] the engaged lunge ends when its first footstep lands
        self._bias = (0.0,) * 6  # low-pass of the corrections e_now (3, 2), row order
        self._planners: dict[tuple[int, ...], LungePlanner] = {}
        self._profile: GainProfile | None = None  # lunge_gain_profile's constant parts for _profile_of
        self._profile_of: Any = None
        self._ramp_tables: dict[int, np.ndarray] = {}  # ramp length n -> G_e per t_first (_ramp_gain)
        self._ramps: dict[int, np.ndarray] = {}  # frames of a double support -> (n + 1, 1) ramp 0 .. 1
        self._nominal: Any = None
        self._quiet: tuple[float, float, bool, float] | None = None  # set on the first tick (_first_tick)
        self.steps: dict[int, dict[str, Any]] = {}  # per footstep: requested, applied, clipped, ticks
        self.unapplied = np.zeros(2)
        self._dev: np.ndarray | None = None  # (4, 2) accumulated deviation (dI, c, dc/dt, p) per plane
        self._dev_frame: int | None = None
        self._M: np.ndarray | None = None
        # stance_share, per engagement: the stance sole's frame (rotation world -> sole), the DCM it absorbs
        # towards (-x, -y) and (+x, +y) in that frame, and the DCM of the engagement's corrections so far
        self._stance_rot = np.eye(2)
        self._absorb = np.zeros((2, 2))
        self._engaged_dcm = np.zeros(2)

    @property
    def events(self) -> list[dict[str, Any]]:
        """What the lunge did, one entry per modified footstep (for summaries and logs)."""
        return footstep_events(self.steps)

    def _lunge_footsteps(self, controller: Any, T: int) -> list[int]:
        plan, dt, t0 = controller.plan, controller.dt, controller.t0
        t_now = controller.time(controller.k)
        out = []
        for i in range(2, len(plan)):
            step = plan[i]
            frame = round((step.t_begin - t0) / dt)
            if frame < T + T_MIN or step.t_begin - t_now < self.params.freeze_before_touchdown:
                continue
            if controller.feet.has_landed(i):  # an early touch-down fixed this foot where it hit the ground
                continue
            if frame > T + self.params.max_lookahead:
                break
            out.append(i)
            if len(out) == len(self.params.ratios):
                break
        return out

    def _planner(self, controller: Any, frames: tuple[int, ...]) -> LungePlanner:
        planner = self._planners.get(frames)
        if planner is None:
            ratios = self.params.ratios[: len(frames)]
            total = sum(ratios)
            weights = [r / total for r in ratios] if total > 0 else [1.0 / len(frames)] * len(frames)
            lunges = [Lunge(frame=f, weight=w) for f, w in zip(frames, weights, strict=True)]
            planner = LungePlanner(controller.gains, lunges, variant=self.params.variant)
            self._planners = {frames: planner}  # frames only move forward: keep the current one
        return planner

    def _record(self, index: int) -> dict[str, Any]:
        return self.steps.setdefault(
            index,
            {"requested": np.zeros(2), "applied": np.zeros(2), "clipped": np.zeros(2), "ticks": 0, "fallbacks": 0},
        )

    def _ds_frames(self, controller: Any, index: int) -> tuple[int, int]:
        step, dt, t0 = controller.plan[index], controller.dt, controller.t0
        return round((step.t_begin - t0) / dt), round((step.t_single - t0) / dt)

    def _reference_change(self, controller: Any, plan: Any, index: int, applied: np.ndarray) -> tuple[int, Any]:
        """Frame and shift of the reference for footstep ``index`` (and all later ones) moved by ``applied``."""
        f0, f1 = self._ds_frames(controller, index)
        if self.params.shape == "step" or f1 <= f0:
            return f0, applied
        fractions = self._ramps.get(f1 - f0)
        if fractions is None:
            fractions = self._ramps[f1 - f0] = (np.arange(f1 - f0 + 1) / (f1 - f0))[:, None]
        return f0, fractions * applied[None, :]

    def _ramp_gain(self, controller: Any, t_first: int, n: int) -> np.ndarray:
        """G_e (3,) of a ramp of ``n`` equal increments from frame T + t_first + 1 on (one step at T + t_first if
        ``n`` is 0), :func:`walker.lipm.lunge.lunge_gain_profile`. A lunge footstep lands T_MIN .. max_lookahead
        frames ahead, so one table per ramp length, built on first use, holds every gain a tick can ask for."""
        profile = self._gain_profile(controller)
        table = self._ramp_tables.get(n)
        if table is None:
            table = self._ramp_tables[n] = profile.ramp_table(n, self.params.max_lookahead)
        return table[t_first]

    def _gain_profile(self, controller: Any) -> GainProfile:
        """:class:`walker.lipm.lunge.GainProfile` of the controller's gains (the ramp tables belong to it)."""
        if self._profile is None or self._profile_of is not controller.gains:
            self._profile_of, self._profile = controller.gains, GainProfile(controller.gains, self.params.variant)
            self._ramp_tables = {}
        return self._profile

    def _ramp_requests(
        self, controller: Any, T: int, e: np.ndarray, indices: list[int]
    ) -> list[tuple[int, tuple[float, float], str]]:
        """Each footstep's share alpha_i of e as a ramp over its double support (lunge_gain_profile)."""
        ratios = self.params.ratios[: len(indices)]
        remaining, out = 1.0, []
        for n, (index, ratio) in enumerate(zip(indices, ratios, strict=False)):
            alpha = remaining if n == len(indices) - 1 else ratio
            remaining -= alpha
            f0, f1 = self._ds_frames(controller, index)
            if len(e) == 4:  # an accumulated deviation: the integral's gain too (rare, computed directly)
                n_ds = max(f1 - f0, 0)
                t, w = (np.arange(f0 + 1, f1 + 1) - T, np.full(n_ds, 1.0 / n_ds)) if n_ds else ([f0 - T], [1.0])
                gain = self._gain_profile(controller)(np.asarray(t), np.asarray(w), integral=True)
            else:
                gain = self._ramp_gain(controller, f0 - T, max(f1 - f0, 0))
            m = alpha * (gain @ e)
            out.append((index, (float(m[0]), float(m[1])), ""))
        return out

    def _step_requests(
        self, controller: Any, T: int, e: np.ndarray, indices: list[int]
    ) -> list[tuple[int, tuple[float, float], str]]:
        """The paper's steps at the landing frames, split by :class:`walker.lipm.LungePlanner`."""
        frames = tuple(self._ds_frames(controller, i)[0] for i in indices)
        frame_to_index = dict(zip(frames, indices, strict=True))
        profile = self._gain_profile(controller) if len(e) == 4 else None
        out = []
        for share in self._planner(controller, frames).plan(T, e[-3:]):
            m = share.m
            if profile is not None:  # the integral's deviation: G_I dI over the preview gains on frames >= T + t
                m = m - share.alpha * profile.GI / profile.tail[max(share.t - 2, 0)] * e[0]
            out.append(
                (frame_to_index.get(share.requested_frame, indices[0]), (float(m[0]), float(m[1])), share.fallback)
            )
        return out

    def _deviation(self, controller: Any, T: int, fresh: np.ndarray) -> np.ndarray:
        """The accumulated deviation D(T) (4, 2): the last one propagated to frame T plus this tick's correction."""
        if self._M is None or self._dev is None or self._dev_frame is None:  # the first tick sets all three
            self._M = deviation_matrix(controller.gains)
            self._dev = np.zeros((4, fresh.shape[1]))
        else:
            for _ in range(T - self._dev_frame):  # one frame per tick (more if a tick brought no correction)
                self._dev = self._M @ self._dev
        self._dev_frame = T
        self._dev[1:] += fresh
        return self._dev

    def _update_deviation(self, controller: Any, T: int, e_now: np.ndarray) -> None:
        """``trigger_on = "deviation"``: accumulate, engage on the deviation's DCM, step it (module docstring)."""
        p = self.params
        dev = self._deviation(controller, T, e_now - np.array(self._bias).reshape(e_now.shape))
        if self._engaged and self._window_end is not None and controller.time(controller.k) >= self._window_end:
            self._engaged = False  # the lunge's footstep has landed
        if not self._engaged:
            omega = controller.gains.lipm.omega
            magnitude = math.hypot(dev[1, 0] + dev[2, 0] / omega, dev[1, 1] + dev[2, 1] / omega)
            if not p.deviation_trigger.engaged(magnitude, False):
                return None
            self._engaged, self._window_end = True, None
        elif p.once and self._window_end is not None:
            return None  # decided: later corrections accumulate for the next footstep
        if self._lunge(controller, T, p.fraction * dev):
            dev[:] = 0.0  # stepped (or, for 1 - fraction of it, left to the preview controller)
        return None

    def update(self, controller: Any, T: int, e_now: np.ndarray, delta: np.ndarray) -> None:
        """One tick: the trigger's state machine, then :meth:`_lunge` while engaged.

        Almost every tick is not engaged; that path is a few float operations on the two arrays, read once each,
        with the thresholds and the low-pass gain unpacked on the first tick (:meth:`_first_tick`).
        """
        quiet = self._quiet
        if quiet is None:
            quiet = self._first_tick(controller)
        on, release, by_deviation, g = quiet
        if g and not self._engaged:  # the bias low-pass: b <- b + g (e - b) per entry of e (3, 2), in floats
            b0, b1, b2, b3, b4, b5 = self._bias
            (e0, e1), (e2, e3), (e4, e5) = e_now.tolist()
            self._bias = (
                b0 + g * (e0 - b0),
                b1 + g * (e1 - b1),
                b2 + g * (e2 - b2),
                b3 + g * (e3 - b3),
                b4 + g * (e4 - b4),
                b5 + g * (e5 - b5),
            )
        if by_deviation:
            return self._update_deviation(controller, T, e_now)
        c_x, c_y = delta.tolist()[0]  # the CoM row of the measurement error
        magnitude = math.hypot(c_x, c_y)  # within 1 ulp of np.hypot; only compared with the thresholds
        if not self._engaged:
            if not self._armed:
                self._armed = magnitude < release
            if not (self._armed and magnitude > on):  # TriggerThreshold.engaged(magnitude, False), unpacked
                return None
            self._engaged, self._armed, self._window_end = True, False, None
        elif not magnitude >= release or (  # not TriggerThreshold.engaged(magnitude, True): NaN releases
            self.params.end_at_landing
            and self._window_end is not None
            and controller.time(controller.k) >= self._window_end
        ):
            self._engaged = False
            return None
        self._lunge(controller, T, self.params.fraction * (e_now - np.array(self._bias).reshape(e_now.shape)))
        return None

    def _first_tick(self, controller: Any) -> tuple[float, float, bool, float]:
        """Keep the nominal plan; (trigger on, release, by deviation, low-pass gain) for :meth:`update`."""
        p = self.params
        self._nominal = controller.plan
        tau = p.bias_time_constant
        gain = min(1.0, controller.dt / tau) if tau > 0 else 0.0  # of the corrections' bias low-pass
        self._quiet = (p.trigger.on, p.trigger.release, p.trigger_on == "deviation", gain)
        return self._quiet

    def _start_stance_share(self, controller: Any, index: int) -> None:
        """At an engagement's first lunge onto footstep ``index``: what the stance foot ``index - 1`` absorbs."""
        stance = controller.plan[index - 1]
        c, s = math.cos(stance.yaw), math.sin(stance.yaw)
        self._stance_rot = np.array([[c, s], [-s, c]])  # world -> sole frame
        k = min(controller.k, len(controller.ref) - 1)
        p_ref = self._stance_rot @ (np.asarray(controller.ref[k], dtype=float) - (stance.x, stance.y))
        t_left = controller.plan[index].t_begin - controller.time(controller.k)
        omega = controller.gains.lipm.omega
        self._absorb = stance_absorbable(self.params.sole, stance.side, p_ref, omega, max(t_left, 0.0))
        if self.params.stance_share_axes == "sagittal":
            self._absorb[:, 1] = 0.0  # no dead zone sideways: the whole lateral DCM is stepped, as in the paper
        self._engaged_dcm = np.zeros(2)

    def _stance_part(self, controller: Any, e_now: np.ndarray) -> np.ndarray:
        """The part of the correction ``e_now`` ((3, 2) rows c, c', p; or (4, 2) with dI first) to step: per axis
        of the stance sole, the engagement's corrections add up to a DCM X, the stance foot absorbs X up to
        ``self._absorb`` (a dead zone) and the lunge steps the rest, S(X) = X - b+ above b+, X + b- below -b-,
        0 between. This tick steps the share (S(X_new) - S(X_old)) / (X_new - X_old) of its correction, so the
        engagement's lunges add up to S(X) exactly (the lunge is linear in e, eqs. 24-25)."""
        omega = controller.gains.lipm.omega
        rows = e_now[-3:]
        R = self._stance_rot
        e_sole = e_now @ R.T  # columns in the sole frame
        d_dcm = R @ (rows[0] + rows[1] / omega)
        x_old = self._engaged_dcm
        x_new = x_old + d_dcm
        self._engaged_dcm = x_new
        lo, hi = self._absorb

        def dead_zone(x: np.ndarray) -> np.ndarray:
            return np.where(x > hi, x - hi, np.where(x < -lo, x + lo, 0.0))

        s_old, s_new = dead_zone(x_old), dead_zone(x_new)
        share = np.zeros(2)
        for j in range(2):
            if abs(x_new[j] - x_old[j]) > 1e-12:
                share[j] = (s_new[j] - s_old[j]) / (x_new[j] - x_old[j])
            else:
                share[j] = 1.0 if s_new[j] != 0.0 else 0.0
        return (e_sole * share) @ R

    def _lunge(self, controller: Any, T: int, e_now: np.ndarray) -> bool:
        """The engaged tick: split ``e_now`` (a correction (3, 2), or an accumulated deviation (4, 2)) over the
        next footsteps and apply it; False if no footstep can take it."""
        from walker.control.walking_controller import Modification

        p = self.params
        indices = self._lunge_footsteps(controller, T)
        if not indices:
            return False
        if self._window_end is None:
            self._window_end = controller.plan[indices[0]].t_begin
            if p.stance_share:
                self._start_stance_share(controller, indices[0])
        if p.stance_share:
            e_now = self._stance_part(controller, e_now)
            if not np.any(e_now):
                return True  # all of it within what the stance foot absorbs: the preview controller balances it
        if p.shape == "ramp":
            requests = self._ramp_requests(controller, T, e_now, indices)
        else:
            requests = self._step_requests(controller, T, e_now, indices)
        for index, request, note in requests:
            adj = distribute(
                controller.plan, index, request, p.limits, nominal=self._nominal, horizon=1 + p.carry_steps
            )
            plan = controller.plan
            for s in adj.steps:
                if s.applied == (0.0, 0.0):
                    continue
                plan = plan.shifted(s.index, *s.applied)
                frame, shift = self._reference_change(controller, plan, s.index, np.array(s.applied))
                controller.apply(
                    Modification(frame=frame, shift=shift, plan=plan, requested=np.array(request), note=note)
                )
                rec = self._record(s.index)
                rec["applied"] = rec["applied"] + np.array(s.applied)
                rec["ticks"] += 1
            first = self._record(index)
            first["requested"] = first["requested"] + np.array(request)
            first["clipped"] = first["clipped"] + np.array(adj.steps[0].clipped if adj.steps else request)
            first["fallbacks"] += bool(note)
            self.unapplied = self.unapplied + np.array(adj.unapplied)
        return True


def stance_absorbable(sole: SoleRectangle, side: str, p_ref: np.ndarray, omega: float, t_left: float) -> np.ndarray:
    """DCM error [m] the stance foot's ZMP can absorb before a footstep lands ``t_left`` seconds later.

    With the ZMP held at an offset d from the reference p_ref (a deviation the sole allows), the DCM error obeys
    xi' = omega (xi - d): from xi_0 it is xi(t) = d + (xi_0 - d) exp(omega t), zero at the landing for
    xi_0 = d (1 - exp(-omega t_left)). The sole allows d up to its edge: the DCM error it absorbs towards each
    side is b = d_edge (1 - exp(-omega t_left)), d_edge the distance from p_ref to that edge (inside the sole's
    margin; 0 if p_ref is beyond it). A lunge needs to step only the rest (the capture point of a finite foot).

    Args:
        sole: the sole rectangle (left-foot numbers, mirrored for a right foot) and its margin.
        side: the stance foot, "left" or "right".
        p_ref: (2,) reference ZMP in the stance sole's frame [m].
        omega: LIPM eigenfrequency sqrt(g / z) [1/s].
        t_left: time until the footstep lands [s], >= 0.
    Returns:
        (2, 2): row 0 towards -x, -y, row 1 towards +x, +y, in the sole frame, each >= 0.
    """
    check_range("stance_absorbable.t_left", t_left, 0.0, unit="s")
    (x_lo, x_hi), (y_lo, y_hi) = sole.bounds(side)
    edge = np.array([[p_ref[0] - x_lo, p_ref[1] - y_lo], [x_hi - p_ref[0], y_hi - p_ref[1]]])
    return np.maximum(edge, 0.0) * (1.0 - math.exp(-omega * t_left))
