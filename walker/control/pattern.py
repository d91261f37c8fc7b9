"""The walking pattern: the footstep plan and everything that depends on it.

The pattern owns the plan, the whole robot's reference ZMP p_ref over every frame of the run (with the
modifications plan changes made to it), the feet trajectory the IK tracks (:class:`walker.gait.FeetTrajectory`)
and the feet point masses' terms D, S sampled from it (:mod:`walker.control.body_model`). :meth:`Pattern.apply`
is the one way any of them changes: a balance strategy's or a pattern law's :class:`~walker.balance.api.PlanChange`,
or the plan change an early touch-down makes (:meth:`Pattern.touch_down`).

Frames: frame j is the pattern's time ``t0 + j dt``. The reference holds ``n_frames`` frames up to the plan's end
and is padded with its last value so that every preview window p_ref(k .. k + 1 + N) exists. The terms are
filled lazily as windows reach them; a plan change at frame k refills them from k on (the past is what the feet
did, and the observer compares measurements against it).
"""

from __future__ import annotations

import itertools

import numpy as np

from walker.balance.api import PlanChange
from walker.control.body_model import FootMasses
from walker.control.config import WalkerConfig
from walker.errors import ConfigError
from walker.gait import FeetTrajectory, FootPose, FootstepPlan, Side
from walker.lipm.reference import ZmpShape, reference_zmp


def forward_stride(plan: FootstepPlan) -> float:
    """[m] Mean forward distance of a footstep from the one before it, in that one's sole frame (walking steps)."""
    steps = list(plan)
    strides = [abs(np.cos(a.yaw) * (b.x - a.x) + np.sin(a.yaw) * (b.y - a.y)) for a, b in itertools.pairwise(steps[1:])]
    return float(np.mean(strides)) if strides else 0.0


def zmp_shape(plan: FootstepPlan, cfg: WalkerConfig) -> ZmpShape:
    """The heel-to-toe ZMP path over each support foot, shortened about its middle for short forward strides (the
    path rolls the ZMP forward with the body; walking sideways or turning on the spot it would only rock the ZMP
    along each foot)."""
    scale = min(forward_stride(plan) / cfg.zmp_path_stride, 1.0) if cfg.zmp_path_stride > 0.0 else 1.0
    mid, half = 0.5 * (cfg.zmp_heel + cfg.zmp_toe), 0.5 * (cfg.zmp_toe - cfg.zmp_heel) * scale
    return ZmpShape(((mid - half, cfg.zmp_inward), (mid + half, cfg.zmp_inward)))


class Pattern:
    """Plan, reference ZMP, feet trajectory and the LIPM body's reference (module docstring).

    Args:
        plan: the footstep plan (world frame; times on the pattern's clock).
        config: the walker's settings (control period, horizon, ZMP path, step height, feet point masses).
        mass: [kg] the robot's mass.
        t0: [s] time of frame 0.
    """

    def __init__(self, plan: FootstepPlan, config: WalkerConfig, mass: float, t0: float) -> None:
        self.dt, self.N, self.t0 = config.control_dt, config.horizon, float(t0)
        self.shape = zmp_shape(plan, config)
        self.plan = self.nominal = plan
        self.n_frames = round((plan.t_final - self.t0) / self.dt) + 1
        if self.n_frames < 1:
            raise ConfigError(f"the plan ends at {plan.t_final:g} s, before the pattern starts at {self.t0:g} s")
        self._plan_ref = (plan, self._reference_of(plan))  # the plan's own reference, for plan-following changes
        self.ref = self._plan_ref[1].copy()
        self.feet = FeetTrajectory(plan, height=config.step_height)
        self.body = FootMasses(mass, config.foot_mass, config.foot_mass_height, config.gravity, self.dt)
        n = len(self.ref)
        self.samples = np.zeros((n, 2, 3))  # [m] sole positions (left, right) at every frame
        self.D = np.full(n, mass * config.gravity)
        self.S = np.zeros((n, 2))
        self.body_ref = np.zeros((n, 2))  # [m] the LIPM body's reference ZMP (FootMasses.body_reference)
        self._sampled = 0  # samples are of the current feet trajectory for frames < _sampled
        self._valid = 0  # D and S are for frames < _valid
        self._body_valid = 0  # body_ref is of the current ref, D and S for frames < _body_valid
        self.ensure(self.N + 3)

    # --------------------------------------------------------------------------------------------- frames

    def time(self, frame: int) -> float:
        return self.t0 + frame * self.dt

    def frame(self, t: float) -> int:
        """The frame of time ``t`` (rounded, within the reference)."""
        return min(max(round((t - self.t0) / self.dt), 0), len(self.ref) - 1)

    def _reference_of(self, plan: FootstepPlan) -> np.ndarray:
        ref = reference_zmp(plan, self.dt, self.shape, t_end=plan.t_final)[round(self.t0 / self.dt) :]
        pad = self.n_frames + self.N + 2 - len(ref)
        return np.vstack([ref, np.repeat(ref[-1:], pad, axis=0)]) if pad > 0 else ref[: self.n_frames + self.N + 2]

    # --------------------------------------------------------------------------------------------- the LIPM

    def ensure(self, upto: int) -> None:
        """Make the feet samples, terms and the LIPM body's reference valid for frames < ``upto``."""
        n = len(self.ref)
        upto = min(upto, n)
        if upto <= self._valid:
            return
        need = min(upto + 1, n)  # a frame's terms need the next frame's sample
        for j in range(self._sampled, need):
            poses = self.feet.poses(self.time(j))
            left, right = poses["left"], poses["right"]
            self.samples[j] = ((left.x, left.y, left.z), (right.x, right.y, right.z))
        self._sampled = max(self._sampled, need)
        a, b = self._valid, upto
        body = self.body
        c = min(self._body_valid, a)
        if b == a + 1 and 0 < a < n - 1 and c == a:  # one frame between two samples: what a control tick adds
            D, S = body.frame_terms(*self.samples[a - 1 : a + 2].tolist())
            self.D[a], self.S[a] = D, S
            self.body_ref[a] = body.frame_reference(self.ref[a].tolist(), D, S)
            self._valid = self._body_valid = b
            return
        block = self.samples[max(a - 1, 0) : min(b + 1, n)]
        if a == 0:
            block = np.concatenate([block[:1], block])  # the end frames have no acceleration
        if b == n:
            block = np.concatenate([block, block[-1:]])
        self.D[a:b], self.S[a:b] = body.terms(block)
        self._valid = b
        self.body_ref[c:b] = body.body_reference(self.ref[c:b], self.D[c:b], self.S[c:b])
        self._body_valid = b

    def window(self, k: int) -> np.ndarray:
        """The LIPM body's reference over frames k .. k + N + 1 (the preview window of frame k), a new array."""
        k = min(k, len(self.ref) - self.N - 2)
        self.ensure(k + self.N + 2)
        return self.body_ref[k : k + self.N + 2].copy()

    def feet_at(self, frame: int) -> np.ndarray:
        """[m] (2, 3) the soles (left, right) at ``frame`` as the terms have them (the last frame's after the end)."""
        frame = min(frame, len(self.ref) - 1)
        self.ensure(frame + 1)
        return self.samples[frame]

    def terms_at(self, frame: int) -> tuple[float, np.ndarray]:
        """D and S (2,) of ``frame`` (the last frame's after the end)."""
        frame = min(frame, len(self.ref) - 1)
        self.ensure(frame + 1)
        return float(self.D[frame]), self.S[frame]

    def soles(self, t: float) -> dict[Side, np.ndarray]:
        """[m] side -> (3,) where the feet trajectory has each sole at ``t`` (planned, or where it landed)."""
        poses = self.feet.poses(max(t, self.t0))
        return {side: np.array([p.x, p.y, p.z]) for side, p in poses.items()}

    # --------------------------------------------------------------------------------------------- changes

    def apply(self, change: PlanChange, k: int) -> np.ndarray:
        """Apply ``change`` at frame ``k`` (time of the change: :meth:`time` of ``k``) to the reference, the feet
        trajectory and the terms; returns the reference shift (2,) it leaves at the end of the run."""
        f = min(max(change.frame, 0), len(self.ref) - 1)
        if change.shift is None:
            old_plan, old = self._plan_ref
            if old_plan is not self.plan:
                old = self._reference_of(self.plan)
            new = self._reference_of(change.plan)
            delta = new[f:] - old[f:]
            self._plan_ref = (change.plan, new)
        elif change.shift.ndim == 1:
            delta = np.broadcast_to(change.shift, (len(self.ref) - f, 2))
        else:
            n = min(len(change.shift), len(self.ref) - f)
            delta = np.concatenate([change.shift[:n], np.repeat(change.shift[n - 1 :], len(self.ref) - f - n, axis=0)])
        self.ref[f:] += delta
        self._body_valid = min(self._body_valid, f)
        self.plan = change.plan
        self.feet.replan(change.plan, self.time(k))
        self._sampled = min(self._sampled, max(k, 0))
        self._valid = min(self._valid, max(k - 1, 0))
        self._body_valid = min(self._body_valid, self._valid)
        return np.array(delta[-1])

    def touch_down(self, side: Side, index: int, t: float, frame: int, early_transfer: bool) -> PlanChange | None:
        """A swing foot that hit the ground at ``t``: the feet stop it where it is (sole parallel), and the plan
        change that follows (None if there is nothing to change): footstep ``index`` moves to where the foot
        stopped, and every later footstep with it (their steps relative to the real stance foot stay as planned,
        so the limits the plan respected still hold), and the reference follows from ``frame`` on (paper section
        4: the swing foot is not moved further once it hit the ground). With ``early_transfer`` the landed
        footstep's support also begins at ``frame`` (:meth:`FootstepPlan.landed_early`): the reference starts its
        transfer onto the foot that has taken the weight instead of holding the stance sole until the planned
        landing."""
        landed: FootPose | None = self.feet.touch_down(side, t)
        if landed is None:
            return None
        step = self.plan[index]
        dx, dy = landed.x - step.x, landed.y - step.y
        t_frame = self.time(frame)
        # a touch-down within a nanosecond of the planned landing is that landing (frame times are sums of floats)
        retime = early_transfer and self.plan.can_land_early(index, t_frame, margin=1e-9)
        if abs(dx) < 1e-4 and abs(dy) < 1e-4 and not retime:
            return None
        plan = self.plan.shifted(index, dx, dy)
        if retime:
            plan = plan.landed_early(index, t_frame)
        return PlanChange(plan=plan, frame=frame, note="touch-down")
