"""Whole-body inverse kinematics for walking: CoM, soles, torso, held posture, joint limits, couplings.

Each iteration linearises the tasks at q and solves the damped, weighted, box-constrained least squares

    min_u   sum_i w_i |J_i M u - e_i|^2 + lambda |u|^2      s.t.   lb <= u_joint <= ub
    lambda = lambda_0 + lambda_LM * sum_i w_i |e_i|^2        (Levenberg-Marquardt: vanishes at the solution)

then moves q <- integrate(q, M u). A control tick runs at most ``max_iterations`` of them, warm-started from
the previous tick's solution extrapolated at constant velocity (targets move smoothly, so the start error is
second order in the tick), and stops as soon as the errors are within the tolerances.

The tasks and their errors e_i (all world-frame differences, matched to the LOCAL_WORLD_ALIGNED Jacobians of
:mod:`walker.kinematics.robot`):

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

**Why a QP-in-disguise rather than plain DLS with clamping:** clamping after the step breaks the descent
direction whenever a limit is active, and the iteration then stalls or chatters at the limit. The joint-limit
(and trust-region) bounds are therefore constraints of the step problem. Bounds are rarely active in walking,
so the unconstrained solution (one Cholesky solve) is used whenever it satisfies them; only otherwise the
bounded QP is solved by DAQP (a dense active-set solver; with bounds only, it needs a handful of iterations).
Both give the same step when no bound is active.

Weights order the tasks: soles and CoM (hard, 10) over torso orientation (1) over a posture task (0.1).
On a robot that can meet all tasks at once (the usual case) the weights change the path, not the solution.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv as _dposv

from walker.errors import ConfigError, check_choice, check_range
from walker.frozen import frozen_result, make
from walker.kinematics.robot import RobotKinematics

_INF = 1e30  # DAQP's infinity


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
    # "python": the solve loop in Python on Pinocchio; "native": the same loop compiled (walker.kinematics.native)
    backend: str = "python"

    def __post_init__(self) -> None:
        if isinstance(self.posture, Mapping):
            object.__setattr__(self, "posture", tuple((str(k), float(v)) for k, v in self.posture.items()))
        object.__setattr__(self, "coupled_joints", tuple((str(a), str(b)) for a, b in self.coupled_joints))
        check_choice("IKConfig.posture_mode", self.posture_mode, ("fixed", "task"))
        check_choice("IKConfig.backend", self.backend, ("python", "native"))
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


@frozen_result  # the native backend builds it with walker.frozen.make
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


class WholeBodyIK:
    """Warm-started whole-body IK (module docstring); :meth:`solve` runs at most ``max_iterations`` steps.

    ``config.backend`` chooses who iterates: this class on Pinocchio ("python", the reference), or the compiled
    loop (:attr:`kernel`, "native": walker.kinematics.native) with the same tasks, maps, damping, bounds and stopping
    rule, built from this object's maps. Either way the warm start and its history stay here."""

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
        self._red_of_joint = np.array([red_of_rep.get(rep[i], -1) for i in range(n)])
        self._cols = np.array(list(range(6)) + [6 + r for r in free])  # v-index of each reduced variable
        self._dependents = np.array([i for i in range(n) if rep[i] != i and rep[i] in red_of_rep], dtype=int)
        self._dep_rep = np.array([rep[i] for i in self._dependents], dtype=int)
        self._dep_red = self._red_of_joint[self._dependents]
        # (reduced column, full column) of each dependent joint: its Jacobian column is added to its group's
        # expand(): the reduced index each velocity entry copies, n_reduced (an appended zero) for held joints
        self._expand_from = np.full(robot.model.nv, 6 + len(free), dtype=int)
        self._expand_from[self._cols] = np.arange(6 + len(free))
        self._expand_from[6 + self._dependents] = self._dep_red
        self._zero1 = np.zeros(1)
        self._dep_pairs = tuple(zip(self._dep_red.tolist(), (6 + self._dependents).tolist(), strict=True))
        self._held = np.array([i for i in range(n) if rep[i] in held_value], dtype=int)
        self._held_value = np.array([held_value[rep[i]] for i in self._held], dtype=float)
        self.n_reduced = 6 + len(free)
        lo = np.full(len(free), -np.inf)
        hi = np.full(len(free), np.inf)
        for i in range(n):
            k = self._red_of_joint[i] - 6
            if k >= 0:
                lo[k] = max(lo[k], robot.lower_limits[i] + config.limit_margin)
                hi[k] = min(hi[k], robot.upper_limits[i] - config.limit_margin)
        bad = [robot.joint_names[free[k]] for k in range(len(free)) if lo[k] > hi[k]]
        if bad:
            raise ConfigError(f"empty joint range (coupled limits or limit_margin) for: {', '.join(bad)}")
        self._lo, self._hi, self._reps = lo, hi, np.array(free, dtype=int)
        self._posture_q = np.array([7 + i for i, _ in posture], dtype=int)
        self._posture_target = np.array([v for _, v in posture], dtype=float)
        # posture rows of the step problem (posture_mode "task" only)
        task = config.posture_mode == "task"
        self._posture_red = np.array([self._red_of_joint[i] for i, _ in posture] if task else [], dtype=int)
        self._posture_rows = np.arange(len(posture)) if task else np.zeros(0, dtype=int)
        # Buffers of the task stack: rows CoM (3), left sole (6), right sole (6), torso orientation (3).
        self._A = np.zeros((18, robot.model.nv))
        self._row_scale = np.sqrt(
            np.repeat([config.weight_com, config.weight_sole, config.weight_sole, config.weight_torso], [3, 6, 6, 3])
        )
        self._row_scale_yaw_free = self._row_scale.copy()
        self._row_scale_yaw_free[17] = 0.0  # world-z row of the torso orientation error
        self._H_posture = np.zeros((self.n_reduced, self.n_reduced))
        np.add.at(self._H_posture, (self._posture_red, self._posture_red), config.weight_posture)
        self._diag = np.diag_indices(self.n_reduced)
        self._q_reps = 7 + self._reps
        self._lb = np.full(self.n_reduced, -_INF)
        self._ub = np.full(self.n_reduced, _INF)
        self._lb_buf, self._ub_buf = self._lb.copy(), self._ub.copy()
        self._views_of: object = None  # the Pinocchio data of self._live (see _views)
        self._live: tuple[np.ndarray, ...] = ()
        self._no_posture = np.zeros(0)  # e_p where no posture task reads it (recomputed for the result)
        self._bind_buffers()
        self.kernel = self._native_kernel()
        self.reset(q_init)

    def _native_kernel(self) -> object | None:
        """The compiled solve loop (``config.backend == "native"``), given this object's maps; else None.

        It keeps no state between calls but its last kinematics (the configuration of its last solve): the
        warm start and the history stay here."""
        if self.config.backend != "native":
            return None
        from walker.kinematics import native

        cfg = self.config
        maps = {
            "cols": self._cols,
            "dep_red": self._dep_red,
            "expand_from": self._expand_from,
            "held": self._held,
            "held_value": self._held_value,
            "reps": self._reps,
            "lo": self._lo,
            "hi": self._hi,
            "dependents": self._dependents,
            "dep_rep": self._dep_rep,
            "posture_q": self._posture_q,
            "posture_target": self._posture_target,
            "posture_red": self._posture_red,
            "row_scale": self._row_scale,
            "row_scale_yaw_free": self._row_scale_yaw_free,
            "weight_posture": cfg.weight_posture,
            "damping": cfg.damping,
            "lm_damping": cfg.lm_damping,
            "tolerance_position": cfg.tolerance_position,
            "tolerance_orientation": cfg.tolerance_orientation,
            "max_joint_step": cfg.max_joint_step,
            "fid_l": self._fid_l,
            "fid_r": self._fid_r,
            "fid_t": self._fid_t,
        }
        return native.load().IK(native.native_model(self.robot.model), maps)

    # ------------------------------------------------------------------------------------------- state

    @property
    def q(self) -> np.ndarray:
        return self._q.copy()

    def reset(self, q: np.ndarray) -> None:
        """Set the warm start: held joints take their angle, couplings are imposed (each group takes its first
        joint's angle), limits are clamped."""
        q = self.robot.check_configuration(q).copy()
        q[3:7] /= np.linalg.norm(q[3:7])
        self._project(q[7:])
        self._q = q
        self._history: list[np.ndarray] = []

    def _project(self, joints: np.ndarray) -> None:
        joints[self._held] = self._held_value
        # np.clip(x, lo, hi) is minimum(maximum(x, lo), hi) (NaN kept), without its Python-level wrapper
        r = joints.take(self._reps)
        np.maximum(r, self._lo, out=r)
        np.minimum(r, self._hi, out=r)
        joints[self._reps] = r
        joints[self._dependents] = joints[self._dep_rep]

    # ------------------------------------------------------------------------------------------- maps

    def reduce(self, J: np.ndarray) -> np.ndarray:
        """J M: columns of a (., nv) Jacobian mapped to the reduced variables (coupled columns summed)."""
        # Column-major, as J[:, cols] makes it: the products of the normal equations depend on the layout
        Jr = J.T.take(self._cols, axis=0).T
        for red, col in self._dep_pairs:  # in order, as np.add.at(Jr.T, dep_red, J[:, dep_cols].T)
            Jr[:, red] += J[:, col]
        return Jr

    def expand(self, u: np.ndarray) -> np.ndarray:
        """M u: a reduced velocity as a full velocity (every coupled joint moves with its group)."""
        # one gather from (u, 0): held joints read the appended zero
        return np.concatenate((u, self._zero1)).take(self._expand_from)

    # ------------------------------------------------------------------------------------------- solving

    def _residuals(self, goal: tuple, with_jacobians: bool):
        """Task errors at the current iterate and, if asked, the normal equations (H, g) of the step."""
        e, e_p = self._errors(goal, with_jacobians)
        if not with_jacobians:
            return e, e_p, None, None
        H, g, cost = self._normal_equations(goal, e, e_p)
        return e, e_p, (H, g), cost

    def _errors(self, goal: tuple, with_jacobians: bool) -> tuple[np.ndarray, np.ndarray]:
        """The 18 task errors and the posture errors at the current iterate (after a kinematics update)."""
        e = self._task_errors(self._goal_lists(goal), with_jacobians)[0]
        return e, self._posture_errors()

    @staticmethod
    def _goal_lists(goal: tuple) -> tuple:
        """The goal with its position vectors as float lists (what :meth:`_task_errors` subtracts from)."""
        c, pl, Rl, pr, Rr, Rt = goal
        return (np.asarray(c, dtype=float).tolist(), pl.tolist(), Rl, pr.tolist(), Rr, Rt)

    def _posture_errors(self) -> np.ndarray:
        return self._posture_target - self._q[self._posture_q]

    def _task_errors(self, goal: tuple, with_jacobians: bool) -> tuple[np.ndarray, list[float]]:
        """The 18 task errors at the current iterate (after a kinematics update), as an array and as floats.

        ``goal`` as :meth:`_goal_lists` makes it. Plain float differences, each the very number numpy's
        elementwise subtraction gives; the rotation errors are log3 of the same matrix products.
        """
        self.robot.update(self._q, jacobians=with_jacobians)
        (cx, cy, cz), (lx, ly, lz), Rl, (rx, ry, rz), Rr, Rt = goal
        com, p_left, R_left, p_right, R_right, R_torso, z_torso, _ = self._views()
        mx, my, mz = com.tolist()
        ax, ay, az = p_left.tolist()
        bx, by, bz = p_right.tolist()
        v = [cx - mx, cy - my, cz - mz, lx - ax, ly - ay, lz - az]
        v += pin.log3(Rl @ R_left.T).tolist()
        v += (rx - bx, ry - by, rz - bz)
        v += pin.log3(Rr @ R_right.T).tolist()
        if Rt is None:
            # Upright, yaw free: the rotation (about a horizontal world axis) that takes the torso's z axis to
            # the world's, angle * (z x e_z) / |z x e_z|; its world-z component is zero (and weighted zero).
            zx, zy, zz = z_torso.tolist()
            sin_tilt = math.hypot(zx, zy)
            k = math.atan2(sin_tilt, zz) / sin_tilt if sin_tilt > 1e-15 else 1.0
            v += (k * zy, -k * zx, 0.0)
        else:
            v += pin.log3(Rt @ R_torso.T).tolist()
        return np.array(v), v

    def _bind_buffers(self) -> None:
        """The hot path's fixed views of its own buffers: the task rows of A, the row scales as columns, the
        joint parts of the step bounds (a copy rebuilds them: copied views would no longer share memory)."""
        A = self._A
        self._A_rows = (A[0:3], A[3:9], A[9:15], A[15:18])
        self._scale_col = self._row_scale[:, None]
        self._scale_col_yaw_free = self._row_scale_yaw_free[:, None]
        self._lb_joints, self._ub_joints = self._lb_buf[6:], self._ub_buf[6:]

    def __getstate__(self) -> dict:
        # views share memory with their base only within one object: a copy (deepcopy, pickle) takes them anew
        # (the live views from its own Pinocchio data, the buffer views from its own buffers)
        state = self.__dict__.copy()
        state["_views_of"], state["_live"] = None, ()
        for name in ("_A_rows", "_scale_col", "_scale_col_yaw_free", "_lb_joints", "_ub_joints"):
            del state[name]
        state["kernel"] = None  # the compiled kernel holds no state of its own: it is built anew
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_buffers()
        self.kernel = self._native_kernel()

    def _views(self) -> tuple[np.ndarray, ...]:
        """Live views into the robot's Pinocchio data (its bindings return arrays that share the data's memory,
        so every update shows through): CoM, left and right sole translation and rotation, torso rotation and
        its z column, CoM Jacobian. Looked up once per data object instead of at every iteration."""
        d = self.robot.data
        if self._views_of is not d:
            oMf = d.oMf
            Ml, Mr, Mt = oMf[self._fid_l], oMf[self._fid_r], oMf[self._fid_t]
            R_torso = Mt.rotation
            self._live = (
                d.com[0],
                Ml.translation,
                Ml.rotation,
                Mr.translation,
                Mr.rotation,
                R_torso,
                R_torso[:, 2],
                d.Jcom,
            )
            self._views_of = d
        return self._live

    def _normal_equations(self, goal: tuple, e: np.ndarray, e_p: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """H = A^T A, g = A^T b of the weighted step problem, and the weighted squared error (needs the
        Jacobians of the last update)."""
        rb, d = self.robot, self.robot.data
        m, world = rb.model, pin.LOCAL_WORLD_ALIGNED
        Rt = goal[5]
        a_com, a_left, a_right, a_torso = self._A_rows
        a_com[:] = self._views()[7]
        a_left[:] = pin.getFrameJacobian(m, d, self._fid_l, world)
        a_right[:] = pin.getFrameJacobian(m, d, self._fid_r, world)
        a_torso[:] = pin.getFrameJacobian(m, d, self._fid_t, world)[3:]
        Ar = self.reduce(self._A)
        if Rt is not None:
            scale, scale_col = self._row_scale, self._scale_col
        else:
            scale, scale_col = self._row_scale_yaw_free, self._scale_col_yaw_free
        Ar *= scale_col
        b = e * scale
        H = Ar.T @ Ar
        g = Ar.T @ b
        cost = float(b @ b)
        if len(self._posture_rows):
            wp = self.config.weight_posture
            e_task = e_p[self._posture_rows]
            H += self._H_posture
            np.add.at(g, self._posture_red, wp * e_task)
            cost += wp * float(e_task @ e_task)
        return H, g, cost

    def _converged(self, e: np.ndarray | list[float]) -> bool:
        """CoM, sole and torso errors within the tolerances (e: the 18 task errors, in blocks of 3)."""
        v = e.tolist() if isinstance(e, np.ndarray) else e
        tp, tr = self.config.tolerance_position, self.config.tolerance_orientation
        sqrt = math.sqrt
        # the norms of _block_norms, each taken only if the ones before it are within tolerance
        return (
            sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) < tp
            and sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]) < tp
            and sqrt(v[9] * v[9] + v[10] * v[10] + v[11] * v[11]) < tp
            and sqrt(v[6] * v[6] + v[7] * v[7] + v[8] * v[8]) < tr
            and sqrt(v[12] * v[12] + v[13] * v[13] + v[14] * v[14]) < tr
            and sqrt(v[15] * v[15] + v[16] * v[16] + v[17] * v[17]) < tr
        )

    def step_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the reduced step u at the current iterate (base unbounded)."""
        qj = self._q[self._q_reps]
        s = self.config.max_joint_step
        lb, ub = self._lb.copy(), self._ub.copy()
        np.maximum(self._lo - qj, -s, out=lb[6:])
        np.minimum(self._hi - qj, s, out=ub[6:])
        return lb, ub

    def solve_step(self, H: np.ndarray, g: np.ndarray, cost: float) -> tuple[np.ndarray, bool]:
        """The reduced step from the normal equations H u = g of the weighted tasks; True if a bound binds.

        ``cost`` is the weighted squared error sum_i w_i |e_i|^2; it scales the Levenberg-Marquardt damping.
        """
        cfg = self.config
        n = len(g)
        diagonal = H.reshape(-1)[:: n + 1] if H.flags.c_contiguous else None  # a view of the diagonal
        if diagonal is not None:
            diagonal += cfg.damping + cfg.lm_damping * cost
        else:
            H[self._diag] += cfg.damping + cfg.lm_damping * cost
        # step_bounds() into fixed buffers (the base rows stay unbounded)
        qj = self._q.take(self._q_reps)
        s = cfg.max_joint_step
        lb, ub = self._lb_buf, self._ub_buf
        np.maximum(np.subtract(self._lo, qj, out=self._lb_joints), -s, out=self._lb_joints)
        np.minimum(np.subtract(self._hi, qj, out=self._ub_joints), s, out=self._ub_joints)
        _, u, info = _dposv(H, g)  # Cholesky solve; H is symmetric positive definite (damped)
        if info == 0 and (u >= lb).all() and (u <= ub).all():
            return u, False
        return self.bounded_step(H, g, lb.copy(), ub.copy()), True

    @staticmethod
    def bounded_step(H: np.ndarray, g: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        """argmin 1/2 u^T H u - g^T u  s.t.  lb <= u <= ub (DAQP)."""
        import daqp

        n = len(g)
        u, _, flag, _ = daqp.solve(H, -g, np.zeros((0, n)), ub.copy(), lb.copy(), np.zeros(n, dtype=np.int32))
        if flag < 1:  # DAQP failed (should not happen for a positive definite H): fall back to a safe clip
            u = np.clip(np.linalg.lstsq(H, g, rcond=None)[0], lb, ub)
        return np.clip(u, lb, ub)

    def solve(self, target: IKTarget, max_iterations: int | None = None) -> IKResult:
        """Up to ``max_iterations`` (default ``config.max_iterations``) steps from the warm start.

        On return the kinematics of the result's ``q`` (the errors are evaluated there last) are at hand for a
        caller that would otherwise run a forward pass of its own: in the robot's Pinocchio data with the Python
        backend, in :attr:`kernel` with the native one (which leaves the Pinocchio data alone).
        """
        iters = self.config.max_iterations if max_iterations is None else max_iterations
        if isinstance(iters, bool) or not isinstance(iters, int) or iters < 0:
            raise ConfigError(f"max_iterations = {iters!r}; valid range is integers >= 0")
        if self.kernel is not None:
            return self._solve_native(target, iters)
        goal = (
            np.asarray(target.com, dtype=float),
            target.left_sole.translation,
            target.left_sole.rotation,
            target.right_sole.translation,
            target.right_sole.rotation,
            target.torso(),
        )
        model = self.robot.model
        if self.config.extrapolate and len(self._history) == 2:
            # Targets move smoothly tick to tick: start from the solution extrapolated at constant velocity,
            # whose error is second order in the tick length, instead of the last solution, whose error is
            # first order. Only converged solutions enter the history, so the extrapolated motion is the
            # targets' motion, not the iteration's progress towards them.
            q = pin.integrate(model, self._history[1], pin.difference(model, self._history[0], self._history[1]))
            self._project(q[7:])
            self._q = q
        taken = constrained = 0
        goal_f = self._goal_lists(goal)
        posture_task = len(self._posture_rows) > 0
        while True:
            last = taken >= iters
            e, v = self._task_errors(goal_f, with_jacobians=not last)
            converged = self._converged(v)
            if last or converged:
                break
            e_p = self._posture_errors() if posture_task else self._no_posture
            H, g, cost = self._normal_equations(goal, e, e_p)
            u, active = self.solve_step(H, g, cost)
            constrained += active
            q = pin.integrate(model, self._q, self.expand(u))
            # Exact by construction; re-imposed so that rounding in integrate can never split a group, and the
            # clip removes the solver's feasibility tolerance.
            self._project(q[7:])
            self._q = q
            taken += 1
        e_p = self._posture_errors()
        result = self._make_result(self._q.copy(), self._q[7:].copy(), e, e_p, taken, constrained, converged)
        self._history = [*self._history[-1:], result.q] if converged else []
        return result

    def _solve_native(self, target: IKTarget, iters: int) -> IKResult:
        """:meth:`solve` by the compiled loop (the same steps; the robot's Pinocchio data is not updated: the
        kinematics of the result are the kernel's, see :attr:`kernel`). One call: it reads the target's arrays in
        place and hands back every array of the result (its own copies), the posture errors too."""
        q, q_result, joints, e, e_p, taken, constrained, converged = self.kernel.solve(  # type: ignore[attr-defined]
            self._q,
            self._history,
            target.com,
            target.left_sole.homogeneous,
            target.right_sole.homogeneous,
            target.torso(),
            iters,
            self.config.extrapolate,
        )
        self._q = q
        result = self._make_result(q_result, joints, e, e_p, taken, constrained, converged)
        self._history = [*self._history[-1:], q_result] if converged else []
        return result

    def _make_result(
        self,
        q: np.ndarray,
        joints: np.ndarray,
        e: np.ndarray,
        e_p: np.ndarray,
        taken: int,
        constrained: int,
        converged: bool,
    ) -> IKResult:
        """The IKResult of a solve, either backend's (``q``, ``joints``: its own arrays), built whole
        (walker.frozen.make: once per control tick)."""
        rb = self.robot
        return make(
            IKResult,
            {
                "q": q,
                "joint_names": rb.joint_names,
                "joint_targets": joints,
                "converged": converged,
                "iterations": taken,
                "constrained_steps": constrained,
                "task_errors": e,
                "posture_errors": e_p,
                "lower_limits": rb.lower_limits,
                "upper_limits": rb.upper_limits,
            },
        )


def posture_of(robot: RobotKinematics, q: np.ndarray, joints: Sequence[str]) -> tuple[tuple[str, float], ...]:
    """The (joint, angle) pairs of ``joints`` at configuration ``q``: a posture to hold."""
    return tuple((j, float(q[7 + robot.joint_index(j)])) for j in joints)
