"""The whole-body walking controller: one tick from a :class:`SensorRecord` to a :class:`JointCommand`.

The controller is a composition of stages, each the one implementation of its step; data flows one way:

1. **estimation** (:class:`walker.estimation.StateEstimator`, the one owner of contact decisions): support foot,
   floating base and CoM from encoders + IMU + the support sole (taken where the plan has it,
   ``WalkerConfig.plan_anchors``), ZMP from the FSRs, the loaded feet. The record is ``sensor_delay_frames`` old.
   A swing foot the estimator finds loaded in the second half of its swing has landed early: the pattern stops
   it there and follows (:meth:`walker.control.pattern.Pattern.touch_down`, paper section 4);
2. **the walker in the LIPM** (:class:`walker.control.lipm_walker.LipmWalker`): the observer's correction, the
   balance strategy's plan change, the pattern law's u(k) and the LIPM body's next state;
3. **body targets, IK, servo targets** (:class:`walker.control.whole_body.WholeBody`) at t(k + 1);
4. the log row (:class:`walker.control.recorder.Recorder`), beside the tick.

**Servo lead.** Position servos low-pass the motion they are sent, and the ZMP (the CoM acceleration) lags the
servo targets by more than the CoM does. The pattern therefore runs ``servo_lead_frames`` = a frames ahead of the
robot: tick k (robot time t0 + k dt) computes the targets of pattern time t0 + (k + 1 + a) dt. The observer
compares a measurement with its state ``sensor_delay_frames + servo_delay_frames`` frames back on the pattern's
time line. The recorder logs the pattern's columns a ticks late, so that row k of a log is the robot at t0 + k dt.

The controller keeps the tick count itself (the robot's clock); it never reads a simulator.
"""

from __future__ import annotations

import numpy as np

from walker.balance.api import BalanceStrategy, PatternLaw
from walker.control.config import WalkerConfig
from walker.control.lipm_walker import LipmWalker
from walker.control.recorder import SUPPORT_CODES, Recorder
from walker.control.robot_setup import RobotSetup
from walker.control.whole_body import WholeBody
from walker.estimation import Estimate, EstimatorConfig, StateEstimator
from walker.gait import FootstepPlan, GaitPhase, phase_at
from walker.interfaces import JointCommand, SensorRecord


class WalkingController:
    """The walker (module docstring). Build once per run; call :meth:`step` once per control tick.

    Args:
        robot: the robot's kinematics, frames and stand pose.
        plan: the footstep plan to walk (world frame, times relative to the start of the run).
        config: controller settings.
        balance: a :class:`~walker.balance.api.BalanceStrategy` beside the preview law, a
            :class:`~walker.balance.api.PatternLaw` instead of it (the MPC), or None.
        t0: [s] time of the first tick (the robot's clock); the pattern's clock is ``lead`` frames ahead.
    """

    def __init__(
        self,
        robot: RobotSetup,
        plan: FootstepPlan,
        config: WalkerConfig | None = None,
        balance: BalanceStrategy | PatternLaw | None = None,
        t0: float = 0.0,
    ) -> None:
        cfg = WalkerConfig() if config is None else config
        self.robot, self.config = robot, cfg
        self.dt, self.lead = cfg.control_dt, cfg.servo_lead_frames
        kin = robot.kinematics
        self.lipm_walker = LipmWalker(plan, cfg, kin.mass, robot.com(), balance, float(t0) + self.lead * self.dt)
        self.pattern = self.lipm_walker.pattern
        soles = robot.sole_positions()
        estimator = EstimatorConfig(
            robot.frames,
            orientation_time_constant=cfg.orientation_time_constant,
            touchdown_force=cfg.touchdown_force * kin.mass * cfg.gravity,
        )
        self.estimator = StateEstimator(kin, estimator, soles["left"], soles["right"])
        self.body = WholeBody(robot, cfg)
        self.recorder = Recorder(self.lead)
        self.k = 0
        self.estimate: Estimate | None = None

    @property
    def t0(self) -> float:
        """[s] the pattern's time of frame 0 (``lead`` frames ahead of the robot's first tick)."""
        return self.pattern.t0

    @property
    def plan(self) -> FootstepPlan:
        return self.pattern.plan

    @property
    def x_hat(self) -> np.ndarray:
        """The observer's current state x_hat(k) (3, 2): rows (c, dc/dt, p), columns (x, y) of the LIPM body."""
        return self.lipm_walker.x_hat

    @property
    def delay(self) -> int:
        """[frames] how old the observer takes its measurements to be, on the pattern's time line."""
        return self.lipm_walker.delay

    def time(self, k: int | None = None) -> float:
        """[s] the pattern's time of frame ``k`` (default: this tick's)."""
        return self.pattern.time(self.k if k is None else k)

    def _touch_down(self, phase: GaitPhase, est: Estimate, t_record: float) -> None:
        """Step 1's follow-up: a swing foot the estimator finds loaded in the second half of its swing has landed
        early; the pattern stops it and follows."""
        sw, cfg, t_next = phase.swing, self.config, self.time(self.k + 1)
        if sw is None or sw.progress(t_next) <= 0.5 or sw.side not in est.loaded:
            return
        if self.pattern.feet.has_landed(sw.index):
            return
        t_contact = t_next if cfg.touchdown_pose == "command" else max(t_record, sw.t_liftoff)
        change = self.pattern.touch_down(sw.side, sw.index, t_contact, self.k + 1, cfg.early_transfer)
        if change is not None:
            self.pattern.apply(change, self.k)

    def step(self, record: SensorRecord) -> JointCommand:
        cfg, k, pattern = self.config, self.k, self.pattern
        t_next = pattern.time(k + 1)
        # 1. estimation, and an early touch-down it shows
        est = self.estimator.update(record, p_world_soles=pattern.soles(record.t) if cfg.plan_anchors else None)
        self.estimate = est
        plan = pattern.plan
        phase = phase_at(plan, t_next)
        self._touch_down(phase, est, record.t)
        # 2. the walker in the LIPM: observer, strategy, pattern law
        zmp = est.zmp.zmp
        correction = self.lipm_walker.correct(est.com, zmp, record.t)
        tick = self.lipm_walker.plan_frame(correction, est)
        x_next = tick.x_next
        # 3. body targets at t(k + 1), IK, servo targets
        if pattern.plan is not plan:  # a touch-down or the strategy changed the plan
            phase = phase_at(pattern.plan, t_next)
        poses = pattern.feet.poses(t_next, phase=phase)
        D, S = pattern.terms_at(k + 1)
        body = pattern.body
        com = body.whole_com(x_next[0], pattern.feet_at(k + 1))
        zmp_next = body.whole_zmp(x_next[2], D, S)
        q_target, ik = self.body.command(com, x_next[1], poses["left"], poses["right"], phase.support, zmp_next)
        # 4. the log row
        # the values of PATTERN_COLUMNS, as floats (tolist: each entry's float, in one call per array)
        planned = (
            *tick.reference.tolist(),
            *com.tolist(),
            *zmp_next.tolist(),
            *x_next[1].tolist(),
            float(phase.index),
            SUPPORT_CODES[phase.support],
            *self.lipm_walker.step_shift.tolist(),
        )
        info = self.recorder.row(k, est, correction.e, ik, planned)
        self.k += 1
        return JointCommand(self.body.joint_names, q_target, info)
