"""Whole-body inverse kinematics for walking: CoM, soles, torso, held posture, joint limits, couplings.

Each iteration linearises the tasks at q and solves the damped, weighted, box-constrained least squares

    min_u   sum_i w_i |J_i M u - e_i|^2 + lambda |u|^2      s.t.   lb <= u_joint <= ub
    lambda = lambda_0 + lambda_LM * sum_i w_i |e_i|^2        (Levenberg-Marquardt: vanishes at the solution)

then moves q <- integrate(q, M u) on the configuration's Lie group. A control tick runs at most
``max_iterations`` of them, warm-started from the last two converged solutions extrapolated at constant velocity,
q_0 = integrate(q_b, difference(q_a, q_b)) (targets move smoothly, so the start error is second order in the
tick), and stops as soon as the errors are within the tolerances.

The tasks and their errors e_i (all world-frame differences, matched to the LOCAL_WORLD_ALIGNED Jacobians J_i):

* CoM position: e = c* - c (3).
* each sole pose: e = (p* - p, log3(R* R^T)) (6).
* torso orientation: e = log3(R* R^T) (3), R* upright with a given yaw; or, by default, *upright with its
  yaw free*: e = angle (z x e_z) / |z x e_z| with z the torso's z axis (the tilt, a horizontal rotation
  vector), the world-z row weighted zero, so only roll and pitch are held.
  A robot with a coupled hip-yaw joint (the Nao) has one degree of freedom fewer than these tasks: it cannot
  choose its torso yaw once both soles are placed, so a prescribed yaw would fight the soles.
* posture of the held joints (arms, head): by default (``posture_mode="fixed"``) they are not variables at
  all, their servo targets are the held angles exactly, and the step problem shrinks to the base and the legs
  (18 variables on a humanoid, instead of 38 on talos); with ``posture_mode="task"`` they are variables with
  the soft task e = q*_j - q_j, free to help the CoM.

**Couplings** (pairs of joints that are one motor, e.g. the Nao's two HipYawPitch joints) are exact by
construction: u holds one velocity per coupled group and M copies it to every joint of the group, so
q_a == q_b bit for bit at every iterate.

**Why a QP rather than plain DLS with clamping:** clamping after the step breaks the descent direction whenever
a limit is active, and the iteration then stalls or chatters at the limit. The joint-limit (and trust-region)
bounds lb = max(lo - q, -max_joint_step), ub = min(hi - q, max_joint_step) are therefore constraints of the step
problem. Bounds are rarely active in walking, so the unconstrained solution of the normal equations
(M^T J^T W J M + lambda I) u = M^T J^T W e (one Cholesky solve) is used whenever it satisfies them; only
otherwise the bounded QP is solved by ProxQP's dense solver with box constraints. Both give the same step when no
bound is active.

Weights order the tasks: soles and CoM (hard, 10) over torso orientation (1) over a posture task (0.1).
On a robot that can meet all tasks at once (the usual case) the weights change the path, not the solution.

**Where it runs:** this module validates the config and the targets and maps the frame and joint names to
indices (the reduced variables, the held joints, the limits); every number of a solve (the tasks, their errors
and Jacobians from Pinocchio, the normal equations and their solve, the bounded step, the integration, the
extrapolation) is computed by the compiled solver ``walker._native.IKSolver`` (native/ik.cpp, docs/native.md),
which also keeps the warm start and its history.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import pinocchio as pin

from walker.errors import ConfigError, check_choice, check_range
from walker.frozen import frozen_result, make
from walker.kinematics import native
from walker.kinematics.robot import RobotKinematics


@dataclass(frozen=True)
class IKConfig:
    """Names and weights of a whole-body IK; robot-specific parts come from here only."""

    left_sole: str  # frame name
    right_sole: str  # frame name
    torso: str  # frame whose orientation is held upright
    coupled_joints: tuple[tuple[str, str], ...] = ()  # pairs driven by one motor: q_a == q_b
    posture: tuple[tuple[str, float], ...] = ()  # [rad] held joints (arms, head) and their angles
    posture_mode: str = "fixed"  # "fixed": held joints are not IK variables; "task": a soft posture task
    weight_com: float = 10.0  # [-]
    weight_sole: float = 10.0  # [-] on both position [m] and orientation [rad] errors
    weight_torso: float = 1.0  # [-]
    weight_posture: float = 0.1  # [-]
    damping: float = 1e-9  # [-] lambda_0, constant Tikhonov damping
    lm_damping: float = 1e-3  # [-] lambda_LM, scales the squared weighted error
    max_iterations: int = 3  # [-] per solve() call (per control tick)
    tolerance_position: float = 1e-6  # [m] CoM and sole positions
    tolerance_orientation: float = 1e-6  # [rad] sole orientations
    limit_margin: float = 0.0  # [rad] kept free inside each joint limit
    max_joint_step: float = 0.5  # [rad] trust region of one iteration, per joint
    extrapolate: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.posture, Mapping):
            object.__setattr__(self, "posture", tuple((str(k), float(v)) for k, v in self.posture.items()))
        object.__setattr__(self, "coupled_joints", tuple((str(a), str(b)) for a, b in self.coupled_joints))
        check_choice("IKConfig.posture_mode", self.posture_mode, ("fixed", "task"))
        for name in ("weight_com", "weight_sole", "weight_torso", "weight_posture"):
            check_range(f"IKConfig.{name}", getattr(self, name), 0.0)
        check_range("IKConfig.damping", self.damping, 0.0)
        check_range("IKConfig.lm_damping", self.lm_damping, 0.0)
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, int) or self.max_iterations < 1:
            raise ConfigError(f"IKConfig.max_iterations = {self.max_iterations!r}; valid range is integers >= 1")
        check_range("IKConfig.tolerance_position", self.tolerance_position, 0.0, lo_open=True, unit="m")
        check_range("IKConfig.tolerance_orientation", self.tolerance_orientation, 0.0, lo_open=True, unit="rad")
        check_range("IKConfig.limit_margin", self.limit_margin, 0.0, unit="rad")
        check_range("IKConfig.max_joint_step", self.max_joint_step, 0.0, lo_open=True, unit="rad")
        for a, b in self.coupled_joints:
            if a == b:
                raise ConfigError(f"IKConfig.coupled_joints: joint {a!r} is coupled to itself")


def _block_norms(e: np.ndarray) -> list[float]:
    """Norms of the consecutive 3-vectors of ``e`` (plain floats: cheaper than numpy for 18 numbers)."""
    v = e.tolist()
    return [math.sqrt(v[i] * v[i] + v[i + 1] * v[i + 1] + v[i + 2] * v[i + 2]) for i in range(0, len(v), 3)]


def upright(yaw: float) -> np.ndarray:
    """Rotation about world z by ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@frozen_result  # walker.control.whole_body.WholeBody builds it with walker.frozen.make every tick
@dataclass(frozen=True)
class IKTarget:
    """What the IK should reach at one tick (world frame)."""

    com: np.ndarray  # [m] (3,)
    left_sole: pin.SE3
    right_sole: pin.SE3
    torso_rotation: np.ndarray | None = None  # (3, 3) full torso orientation
    torso_yaw: float | None = None  # [rad] upright with this yaw; neither given: upright, yaw free

    def torso(self) -> np.ndarray | None:
        """The torso orientation target, or None for "upright, yaw free"."""
        if self.torso_rotation is not None:
            return np.asarray(self.torso_rotation, dtype=float)
        if self.torso_yaw is not None:
            return upright(self.torso_yaw)
        return None


@dataclass(frozen=True)
class IKReport:
    """How far the returned configuration is from the targets (errors after the last iteration)."""

    iterations: int  # steps taken in this call
    converged: bool  # CoM, sole and torso errors within the tolerances
    com_error: float  # [m] |c* - c|
    left_position_error: float  # [m]
    left_orientation_error: float  # [rad]
    right_position_error: float  # [m]
    right_orientation_error: float  # [rad]
    torso_error: float  # [rad]
    posture_error: float  # [rad] largest held-joint error
    constrained_steps: int  # iterations in which a joint-limit or step bound was active
    at_limits: tuple[str, ...] = field(default=())  # joints within 1e-9 rad of a limit


@frozen_result  # WholeBodyIK.solve builds it with walker.frozen.make
@dataclass(frozen=True)
class IKResult:
    q: np.ndarray  # full configuration (base pose + joints), the warm start of the next call
    joint_names: tuple[str, ...]
    joint_targets: np.ndarray  # [rad] in joint_names order: the servo targets
    converged: bool  # CoM, sole and torso errors within the tolerances
    iterations: int  # steps taken in this call
    constrained_steps: int  # of which with an active joint-limit or step bound
    task_errors: np.ndarray = field(repr=False)  # (18,) CoM, left sole (p, R), right sole (p, R), torso
    posture_errors: np.ndarray = field(repr=False)  # [rad] held joints
    lower_limits: np.ndarray = field(repr=False)
    upper_limits: np.ndarray = field(repr=False)

    @property
    def com_error(self) -> float:
        """[m] |c* - c| (the report's, without building the report)."""
        x, y, z = self.task_errors[:3].tolist()
        return math.sqrt(x * x + y * y + z * z)  # _block_norms(task_errors)[0]

    @cached_property
    def report(self) -> IKReport:
        """The errors in detail (computed on first access: the control loop rarely needs it every tick)."""
        n = _block_norms(self.task_errors)
        j = self.joint_targets
        near = np.flatnonzero((j - self.lower_limits < 1e-9) | (self.upper_limits - j < 1e-9))
        e_p = self.posture_errors
        return IKReport(
            iterations=self.iterations,
            converged=self.converged,
            com_error=n[0],
            left_position_error=n[1],
            left_orientation_error=n[2],
            right_position_error=n[3],
            right_orientation_error=n[4],
            torso_error=n[5],
            posture_error=float(np.max(np.abs(e_p))) if len(e_p) else 0.0,
            constrained_steps=self.constrained_steps,
            at_limits=tuple(self.joint_names[i] for i in near),
        )

    def targets_by_name(self) -> dict[str, float]:
        return dict(zip(self.joint_names, (float(v) for v in self.joint_targets), strict=True))


@dataclass(frozen=True)
class StepProblem:
    """The step problem of one iteration (module docstring), as the compiled solver forms it."""

    Ar: np.ndarray  # (18, n_reduced) diag(sqrt(w)) J M: the weighted task rows in the reduced variables
    b: np.ndarray  # (18,) diag(sqrt(w)) e
    H: np.ndarray  # (n_reduced, n_reduced) Ar^T Ar (+ w_p on posture rows) + lambda I
    g: np.ndarray  # (n_reduced,) Ar^T b (+ w_p e_p on posture rows)
    cost: float  # sum_i w_i |e_i|^2: the weighted squared error that scales lambda_LM
    lb: np.ndarray  # (n_reduced,) step bounds; the base rows -inf
    ub: np.ndarray  # (n_reduced,) the base rows +inf


class WholeBodyIK:
    """Warm-started whole-body IK (module docstring); :meth:`solve` runs at most ``max_iterations`` steps.

    This class checks the config, builds the reduced variables from the joint names (couplings, held joints,
    limits) and hands them to the compiled solver (:attr:`kernel`), which iterates and keeps the warm start.
    """

    def __init__(self, robot: RobotKinematics, config: IKConfig, q_init: np.ndarray) -> None:
        self.robot = robot
        self.config = config
        self._fid_l = robot.frame_id(config.left_sole)
        self._fid_r = robot.frame_id(config.right_sole)
        self._fid_t = robot.frame_id(config.torso)
        n = robot.n_joints
        # Union-find over coupled joints: each group is represented by its first joint in model order.
        parent = list(range(n))

        def find(i: int) -> int:
            while parent[i] != i:
                i = parent[i]
            return i

        for a, b in config.coupled_joints:
            ra, rb = find(robot.joint_index(a)), find(robot.joint_index(b))
            parent[max(ra, rb)] = min(ra, rb)
        rep = [find(i) for i in range(n)]
        posture = [(robot.joint_index(j), v) for j, v in config.posture]
        # Held groups (posture_mode "fixed"): every joint of a group with a held joint takes the held angle.
        held_value: dict[int, float] = {}
        if config.posture_mode == "fixed":
            for i, v in posture:
                if rep[i] in held_value and held_value[rep[i]] != v:
                    raise ConfigError(
                        f"IKConfig.posture holds coupled joints at different angles "
                        f"({robot.joint_names[i]} = {v:g} rad)"
                    )
                held_value[rep[i]] = v
        free = sorted({r for r in rep if r not in held_value})
        red_of_rep = {r: 6 + k for k, r in enumerate(free)}
        red_of_joint = [red_of_rep.get(rep[i], -1) for i in range(n)]
        dependents = [i for i in range(n) if rep[i] != i and rep[i] in red_of_rep]
        self.n_reduced = 6 + len(free)
        # expand(): the reduced index each velocity entry copies; n_reduced (a zero) for held joints
        expand_from = [self.n_reduced] * robot.model.nv
        cols = list(range(6)) + [6 + r for r in free]  # v index of each reduced variable
        for k, c in enumerate(cols):
            expand_from[c] = k
        for i in dependents:
            expand_from[6 + i] = red_of_joint[i]
        lo = [-math.inf] * len(free)
        hi = [math.inf] * len(free)
        for i in range(n):
            k = red_of_joint[i] - 6
            if k >= 0:
                lo[k] = max(lo[k], float(robot.lower_limits[i]) + config.limit_margin)
                hi[k] = min(hi[k], float(robot.upper_limits[i]) - config.limit_margin)
        bad = [robot.joint_names[free[k]] for k in range(len(free)) if lo[k] > hi[k]]
        if bad:
            raise ConfigError(f"empty joint range (coupled limits or limit_margin) for: {', '.join(bad)}")
        held = [i for i in range(n) if rep[i] in held_value]
        task = config.posture_mode == "task"
        self._maps: dict[str, Any] = {
            "fid_left": self._fid_l,
            "fid_right": self._fid_r,
            "fid_torso": self._fid_t,
            "cols": cols,
            # (reduced column, full column) of each coupled follower: its Jacobian column is added to its group's
            "dep_pairs": [(red_of_joint[i], 6 + i) for i in dependents],
            "expand_from": expand_from,
            "held": held,
            "held_value": [held_value[rep[i]] for i in held],
            "reps": free,
            "lo": lo,
            "hi": hi,
            "dependents": dependents,
            "dep_rep": [rep[i] for i in dependents],
            "posture_q": [7 + i for i, _ in posture],
            "posture_target": [float(v) for _, v in posture],
            "posture_red": [red_of_joint[i] for i, _ in posture] if task else [],  # the posture task's rows
            "weight_com": config.weight_com,
            "weight_sole": config.weight_sole,
            "weight_torso": config.weight_torso,
            "weight_posture": config.weight_posture,
            "damping": config.damping,
            "lm_damping": config.lm_damping,
            "tolerance_position": config.tolerance_position,
            "tolerance_orientation": config.tolerance_orientation,
            "max_joint_step": config.max_joint_step,
        }
        self._iterations, self._extrapolate = config.max_iterations, config.extrapolate
        self._jacobians_at_result = False
        self.kernel = self._build_kernel()
        self.reset(q_init)

    def _build_kernel(self) -> Any:
        """The compiled solver on the robot's own model (frames included), given this object's maps."""
        kernel = native.load().IKSolver(self.robot.model.saveToString(), self._maps)
        kernel.jacobians_at_result = self._jacobians_at_result
        return kernel

    def __getstate__(self) -> dict:
        # the compiled solver is rebuilt by a copy (deepcopy, pickle) from the model and the maps; its state (the
        # warm start and the history of converged solutions) is carried as arrays
        state = self.__dict__.copy()
        state["kernel"] = self.kernel.state()
        return state

    def __setstate__(self, state: dict) -> None:
        q, history = state.pop("kernel")
        self.__dict__.update(state)
        self.kernel = self._build_kernel()
        self.kernel.set_state(q, history)

    # ------------------------------------------------------------------------------------------- state

    @property
    def jacobians_at_result(self) -> bool:
        """Whether :meth:`solve` evaluates its result with the Jacobians too (the CoM and frame Jacobians at the
        returned q, which the servo stage's static torques read: :class:`walker.control.servo_targets.
        ServoTargets` turns it on). Off, a solve that runs out of iterations evaluates its result's placements only.
        """
        return self._jacobians_at_result

    @jacobians_at_result.setter
    def jacobians_at_result(self, on: bool) -> None:
        self._jacobians_at_result = bool(on)
        self.kernel.jacobians_at_result = self._jacobians_at_result

    @property
    def q(self) -> np.ndarray:
        """The warm start of the next solve (a copy)."""
        return self.kernel.q

    def reset(self, q: np.ndarray) -> None:
        """Set the warm start: the quaternion normalised, held joints at their angle, couplings imposed (each group
        takes its first joint's angle), limits clamped; forgets the converged history."""
        self.kernel.reset(self.robot.check_configuration(q))

    # ------------------------------------------------------------------------------------------- solving

    def solve(self, target: IKTarget, max_iterations: int | None = None) -> IKResult:
        """Up to ``max_iterations`` (default ``config.max_iterations``) steps from the warm start.

        On return the compiled solver's kinematics are those of the result's ``q`` (its errors are evaluated there
        last): the servo stage (:class:`walker.control.servo_targets.ServoTargets`) reads them instead of running
        a forward pass of its own. The robot's Pinocchio data is not touched.
        """
        iters = self._iterations if max_iterations is None else max_iterations
        if type(iters) is not int or iters < 0:
            raise ConfigError(f"max_iterations = {iters!r}; valid range is integers >= 0")
        try:
            torso = target.torso_rotation
            if torso is None and target.torso_yaw is not None:
                torso = upright(target.torso_yaw)  # IKTarget.torso()
            q, joints, e, e_p, taken, constrained, converged = self.kernel.solve(
                target.com, target.left_sole.homogeneous, target.right_sole.homogeneous, torso, iters, self._extrapolate
            )
        except (AttributeError, TypeError, ValueError) as exc:
            raise _target_error(target, exc) from None
        return make(
            IKResult,
            {
                "q": q,
                "joint_names": self.robot.joint_names,
                "joint_targets": joints,
                "converged": converged,
                "iterations": taken,
                "constrained_steps": constrained,
                "task_errors": e,
                "posture_errors": e_p,
                "lower_limits": self.robot.lower_limits,
                "upper_limits": self.robot.upper_limits,
            },
        )

    def step_problem(self, target: IKTarget) -> StepProblem:
        """The step problem the next iteration would solve at the warm start (for inspection and tests)."""
        try:
            p = self.kernel.step_problem(
                target.com, target.left_sole.homogeneous, target.right_sole.homogeneous, target.torso()
            )
        except (AttributeError, TypeError, ValueError) as exc:
            raise _target_error(target, exc) from None
        return StepProblem(**p)

    def expand(self, u: np.ndarray) -> np.ndarray:
        """M u: a reduced velocity as a full velocity (every coupled joint moves with its group, held joints not)."""
        u = np.asarray(u, dtype=float)
        if u.shape != (self.n_reduced,):
            raise ConfigError(f"reduced velocity has shape {u.shape}; expected ({self.n_reduced},)")
        return self.kernel.expand(u)


def _target_error(target: object, exc: Exception) -> ConfigError:
    """The error for a target the compiled solver refused (``exc``), naming the field."""
    if not isinstance(target, IKTarget):
        return ConfigError(f"the IK target must be an IKTarget, got {type(target).__name__}")
    for name in ("left_sole", "right_sole"):
        if not isinstance(getattr(target, name), pin.SE3):
            return ConfigError(f"IKTarget.{name} must be a pinocchio.SE3, got {type(getattr(target, name)).__name__}")
    return ConfigError(str(exc))


def posture_of(robot: RobotKinematics, q: np.ndarray, joints: Sequence[str]) -> tuple[tuple[str, float], ...]:
    """The (joint, angle) pairs of ``joints`` at configuration ``q``: a posture to hold."""
    return tuple((j, float(q[7 + robot.joint_index(j)])) for j in joints)
