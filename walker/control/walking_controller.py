"""The whole-body walking controller: one tick from a :class:`SensorRecord` to a :class:`JointCommand`.

One tick at frame k (time ``t0 + k dt``) flows one way:

1. **estimation**: support foot, floating base and CoM from encoders + IMU + the support sole, ZMP from the FSRs
   (:class:`walker.estimation.StateEstimator`); the record is ``sensor_delay_frames`` old;
2. **observer** (eq. 14) with delay compensation: the measurement y(k - d) is ``d = sensor_delay_frames`` old, so
   the observer runs on the delayed time line, x_obs(k - d + 1) = A0 x_obs(k - d) + L delta + b u(k - d) with
   delta = y(k - d) - C_m x_obs(k - d), and the current state x_hat(k) is predicted from it through the inputs
   u(k - d + 1 .. k - 1) already sent (a Smith predictor). The observer error then decays with eig(A0 - L C_m)
   as without delay; comparing y(k - d) with a stored x_hat(k - d) and correcting x_hat(k) instead closes a
   delayed loop that diverges with the paper's gains. With d = 0 this is exactly eq. 14: e(k) = L delta(k)
   enters x_hat(k + 1);
3. **balance strategy**: may modify the footsteps and the reference ZMP from the error (lunge, capture point);
4. **reference ZMP**: the window p_ref(k .. k + 1 + N) of the (modified) plan;
5. **preview controller**: u(k) and x_hat(k + 1) for both planes (eq. 6, :class:`ObservedPreviewController`);
6. **swing feet + IK**: sole targets at t(k + 1) from the plan (with early touch-down), CoM target
   (x_hat(k + 1), constant height), torso upright; the IK solution's joint angles are the servo targets.

The controller keeps the tick count itself (the robot's clock); it never reads MuJoCo.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from walker.control.compliance import ComplianceFeedforward
from walker.control.config import WalkerConfig
from walker.control.robot_setup import RobotSetup
from walker.estimation import EstimatorConfig, StateEstimator
from walker.gait import FeetTrajectory, FootstepPlan, phase_at
from walker.interfaces import JointCommand, SensorRecord
from walker.kinematics import IKTarget, WholeBodyIK, sole_placement
from walker.lipm import LipmParams, observer_gain, preview_gains
from walker.lipm.preview import PreviewController
from walker.lipm.reference import ZmpShape, reference_zmp

SUPPORT_CODES = {"double": 0, "left": 1, "right": 2}


@dataclass(frozen=True)
class Modification:
    """A change of the plan decided by a balance strategy at one tick."""

    frame: int  # first reference frame the shift applies to
    shift: np.ndarray  # [m] (2,): added to the reference ZMP from ``frame`` on (x, y), the paper's step p^m
    # (eqs. 17-18); or (n, 2): per-frame additions from ``frame`` on, the last row holding to the end
    # (a strategy whose reference follows the moved footsteps' own ZMP path, e.g. the capture point)
    plan: FootstepPlan  # the plan with the footsteps moved accordingly
    requested: np.ndarray  # [m] (2,) what the strategy asked for before limits
    note: str = ""


class WalkingController:
    """The walker (module docstring). Build once per run; call :meth:`step` once per control tick.

    Args:
        robot: the robot's kinematics, frames and stand pose.
        plan: the footstep plan to walk (world frame, times relative to the start of the run).
        config: controller settings.
        balance: optional balance strategy with ``update(controller, frame, e, delta) -> Modification | None``.
        t0: [s] time of the first tick.
        pattern: optional pattern generator replacing steps 4-5 (e.g. :class:`walker.balance.mpc_walker.
            MpcWalkerPattern`): ``control(controller, k) -> u(k)``, it may switch ``plan`` / ``feet``; its
            ``zmp_ref_now`` is logged as the reference ZMP.
    """

    def __init__(self, robot: RobotSetup, plan: FootstepPlan, config: WalkerConfig | None = None,
                 balance: object | None = None, t0: float = 0.0, pattern: object | None = None) -> None:
        config = WalkerConfig() if config is None else config
        self.robot, self.config, self.balance, self.pattern = robot, config, balance, pattern
        cfg = config
        self.lipm = LipmParams(dt=cfg.control_dt, com_height=cfg.com_height, gravity=cfg.gravity)
        self.gains = preview_gains(self.lipm, cfg.preview_weights)
        self.L = observer_gain(self.lipm, cfg.observer_weights)
        self.dt = cfg.control_dt
        self.t0 = float(t0)
        self.N = cfg.horizon
        self.shape = ZmpShape(((cfg.zmp_heel, cfg.zmp_inward), (cfg.zmp_toe, cfg.zmp_inward)))
        self.plan = plan
        # the whole reference, padded so that every preview window exists; balance strategies add shifts to it
        self.n_frames = round((plan.t_final - self.t0) / self.dt) + 1
        self.ref = self._reference(plan)
        self.feet = FeetTrajectory(plan, height=cfg.step_height)
        kin = robot.kinematics
        self.ik = WholeBodyIK(kin, robot.ik_config(cfg.ik_iterations), robot.q_stand.copy())
        soles = robot.sole_positions()
        self.estimator = StateEstimator(kin, EstimatorConfig(robot.frames), soles["left"], soles["right"])
        com0 = robot.com()
        self.com_z = float(com0[2])
        # observer state x_hat (3, 2): rows (c, dc/dt, p), columns (x, y); at rest with the ZMP under the CoM
        self.x_hat = np.array([com0[:2], [0.0, 0.0], com0[:2]])
        self.preview = PreviewController(self.gains)
        self.integral = self.preview.rest_integral(self.x_hat, self.ref[0])
        self.A0 = self.gains.model.A0
        self.delay = int(cfg.sensor_delay_frames)
        self.x_obs = self.x_hat.copy()  # observer state on the delayed time line, x_obs(k - d)
        self.inputs: deque[np.ndarray] = deque([np.zeros(2)] * self.delay, maxlen=max(self.delay, 1))
        self.k = 0
        self.weight = kin.mass * cfg.gravity
        self.step_shift = np.zeros(2)  # total footstep modification so far (x, y)
        self.joint_names = kin.joint_names
        self.last_ik = None
        self.estimate = None
        self.compliance = None
        if cfg.servo_feedforward and robot.servo_stiffness is not None:
            self.compliance = ComplianceFeedforward(kin, robot.servo_stiffness, robot.frames.left_sole,
                                                    robot.frames.right_sole, robot.coupled_joints)

    # --------------------------------------------------------------------------------------------- plan

    def _reference(self, plan: FootstepPlan) -> np.ndarray:
        ref = reference_zmp(plan, self.dt, self.shape, t_end=plan.t_final)
        start = round(self.t0 / self.dt)
        ref = ref[start:]
        pad = self.n_frames + self.N + 2 - len(ref)
        if pad > 0:
            ref = np.vstack([ref, np.repeat(ref[-1:], pad, axis=0)])
        return ref

    def time(self, k: int | None = None) -> float:
        return self.t0 + (self.k if k is None else k) * self.dt

    def window(self, k: int) -> np.ndarray:
        k = min(k, len(self.ref) - self.N - 2)
        return self.ref[k:k + self.N + 2]

    def apply(self, mod: Modification) -> None:
        """Apply a balance strategy's modification: shift the reference from its frame on, switch plans."""
        shift = np.asarray(mod.shift, dtype=float)
        if shift.ndim == 1:
            self.ref[mod.frame:] += shift
        else:
            n = min(len(shift), len(self.ref) - mod.frame)
            self.ref[mod.frame:mod.frame + n] += shift[:n]
            self.ref[mod.frame + n:] += shift[n - 1]
            shift = shift[n - 1]
        self.step_shift = self.step_shift + shift
        self.plan = mod.plan
        self.feet.replan(mod.plan, self.time(self.k))

    def _plan_soles(self, t: float) -> dict[str, np.ndarray]:
        """Where the feet trajectory has the soles at time ``t`` (planned, or where they touched down early)."""
        poses = self.feet.poses(max(t, self.t0))
        return {side: np.array([p.x, p.y, p.z]) for side, p in poses.items()}

    def _follow_landing(self, index: int, landed: object, frame: int) -> None:
        """After an early touch-down, footstep ``index`` is where the foot stopped: move it there in the plan
        (later footsteps keep their places) and let the reference ZMP follow, so that the reference stays on
        the real support foot (paper section 4: the swing foot must not be moved further once it hit the
        ground)."""
        step = self.plan[index]
        dx, dy = float(landed.x) - step.x, float(landed.y) - step.y  # type: ignore[attr-defined]
        if abs(dx) < 1e-4 and abs(dy) < 1e-4:
            return
        plan = self.plan.shifted(index, dx, dy)
        if index + 1 < len(plan):
            plan = plan.shifted(index + 1, -dx, -dy)
        new_ref = self._reference(plan)
        frame = min(frame, len(self.ref) - 1)
        self.ref[frame:] = new_ref[frame:len(self.ref)] if len(new_ref) >= len(self.ref) else self.ref[frame:]
        self.plan = plan
        self.feet.replan(plan, self.time(self.k))

    # --------------------------------------------------------------------------------------------- tick

    def step(self, record: SensorRecord) -> JointCommand:
        cfg, k = self.config, self.k
        t_next = self.time(k + 1)
        # 1. estimation (the support anchor follows the feet trajectory: planned or early-landed pose)
        est = self.estimator.update(record, p_world_soles=self._plan_soles(record.t) if cfg.plan_anchors else None)
        self.estimate = est  # for balance hooks that read the measured state (capture point: measured DCM)
        # 2. observer: delayed measurement error, observer update on the delayed time line, prediction to now
        delta = np.zeros((2, 2))
        has_measurement = est.zmp.zmp is not None
        if has_measurement and cfg.observer_feedback:
            delta[0] = est.com[:2] - self.x_obs[0]
            delta[1] = np.asarray(est.zmp.zmp[:2]) - self.x_obs[2]
        e = self.L @ delta
        if self.delay:
            x = self.A0 @ self.x_obs + e
            x[2] += self.dt * self.inputs[0]
            self.x_obs = x
            for u_past in list(self.inputs)[1:]:
                x = self.A0 @ x
                x[2] += self.dt * u_past
            e_now = np.linalg.matrix_power(self.A0, self.delay - 1) @ e  # this tick's correction of x_hat(k)
            self.x_hat, T = x, k - 1
        else:
            e_now, T = e, k
        # 3. balance strategy: e_now enters the state of frame T + 1 (paper eqs. 15-32)
        if self.balance is not None and np.any(e_now):
            mod = self.balance.update(self, T, e_now, delta)
            if mod is not None:
                self.apply(mod)
        # 4-5. reference window and preview control (eq. 6)
        if self.pattern is None:
            u, self.integral = self.preview.step(self.x_hat, self.integral, self.window(k))
        else:
            u = self.pattern.control(self, k)  # type: ignore[attr-defined]
        x_next = self.A0 @ self.x_hat
        if not self.delay:
            x_next += e  # eq. 14
        x_next[2] += self.dt * u
        if self.delay:
            self.inputs.append(u)
        else:
            self.x_obs = x_next
        self.x_hat = x_next
        # 6. swing feet and IK at t(k + 1)
        ph = phase_at(self.plan, t_next)
        if ph.swing is not None and ph.swing.progress(t_next) > 0.5:
            fsr = record.fsr_left if ph.swing.side == "left" else record.fsr_right
            if float(np.sum(fsr)) > cfg.touchdown_force * self.weight and not self.feet.has_landed(ph.swing.index):
                landed = self.feet.touch_down(ph.swing.side, t_next)
                if landed is not None:
                    self._follow_landing(ph.swing.index, landed, k + 1)
        poses = self.feet.poses(t_next)
        com_target = np.array([x_next[0, 0], x_next[0, 1], self.com_z])
        if cfg.com_feedforward:
            com_target[:2] += cfg.com_feedforward * x_next[1]
        left, right = poses["left"], poses["right"]
        target = IKTarget(com=com_target, left_sole=sole_placement(left.x, left.y, left.z, left.yaw),
                          right_sole=sole_placement(right.x, right.y, right.z, right.yaw))
        result = self.ik.solve(target)
        self.last_ik = result
        q_target = result.joint_targets
        if self.compliance is not None:
            tau = self.compliance.torques(result.q, ph.support, x_next[2], x_next[0], cfg.gravity, cfg.com_height)
            q_target = q_target + cfg.servo_feedforward * self.compliance.offsets(tau)
        support = "double" if ph.support is None else ph.support
        if self.pattern is None:
            ref_now = self.ref[min(k, len(self.ref) - 1)]
        else:
            ref_now = self.pattern.zmp_ref_now  # type: ignore[attr-defined]  # the MPC's ZMP for frame k
        zmp_meas = est.zmp.zmp if has_measurement else (np.nan, np.nan)
        info = {
            "frame": float(k),
            "sensor_t": record.t,
            "zmp_ref_x": ref_now[0], "zmp_ref_y": ref_now[1],
            "zmp_x": float(zmp_meas[0]), "zmp_y": float(zmp_meas[1]),
            "com_x": float(est.com[0]), "com_y": float(est.com[1]), "com_z": float(est.com[2]),
            "com_ref_x": float(x_next[0, 0]), "com_ref_y": float(x_next[0, 1]),
            "obs_zmp_x": float(x_next[2, 0]), "obs_zmp_y": float(x_next[2, 1]),
            "obs_com_vel_x": float(x_next[1, 0]), "obs_com_vel_y": float(x_next[1, 1]),
            "e_com_x": float(e[0, 0]), "e_com_y": float(e[0, 1]),
            "step_index": float(ph.index), "support": float(SUPPORT_CODES[support]),
            "step_mod_x": float(self.step_shift[0]), "step_mod_y": float(self.step_shift[1]),
            "ik_iterations": float(result.report.iterations), "ik_com_error": float(result.report.com_error),
        }
        self.k += 1
        return JointCommand(self.joint_names, q_target, info)
