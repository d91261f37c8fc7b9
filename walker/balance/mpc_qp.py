"""Building the Herdt MPC's QP: parameters, prediction matrices and per-support-pattern matrices.

See :mod:`walker.balance.mpc` for the formulation. Everything here is built once (per parameter set, and
per support pattern) and never touched in the control loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from walker.balance.limits import StepLimits
from walker.errors import check_choice, check_range


@dataclass(frozen=True)
class SoleRectangle:
    """Sole of a left foot around its sole-frame origin (right foot mirrored in y); Nao numbers."""

    front: float = 0.100  # [m] origin to toe
    back: float = 0.055  # [m] origin to heel
    inner: float = 0.039  # [m] origin to the inner edge
    outer: float = 0.052  # [m] origin to the outer edge
    margin: float = 0.01  # [m] safety margin removed on every side

    def __post_init__(self) -> None:
        for name in ("front", "back", "inner", "outer"):
            check_range(f"SoleRectangle.{name}", getattr(self, name), lo=0.0, unit="m")
        half = min(self.front + self.back, self.inner + self.outer) / 2
        check_range("SoleRectangle.margin", self.margin, lo=0.0, hi=half, hi_open=True, unit="m")

    def bounds(self, side: str) -> tuple[tuple[float, float], tuple[float, float]]:
        """((x_lo, x_hi), (y_lo, y_hi)) [m] of the ZMP relative to the sole origin."""
        m = self.margin
        x = (-self.back + m, self.front - m)
        y = (-self.inner + m, self.outer - m) if side == "left" else (-self.outer + m, self.inner - m)
        return x, y

    def centre(self, side: str) -> tuple[float, float]:
        (x0, x1), (y0, y1) = self.bounds(side)
        return (x0 + x1) / 2, (y0 + y1) / 2


@dataclass(frozen=True)
class MpcParams:
    """Parameters of the Herdt MPC.

    Weights: velocity tracking ``a = 1``, ZMP centring ``b = 10``, jerk ``g = 1e-5``. With ``b = 1`` the
    lateral centre line of the gait drifted by ~3 cm on the LIPM (Herdt's cost does not anchor it);
    ``b = 10`` keeps it centred at the price of a mean forward speed ~6 % below the command (the cost
    tracks the velocity at every sample, against the ZMP sitting still on each foot). Of ``limits`` the
    MPC uses the reach (``max_length``, ``min_width``, ``max_width``); ``max_dx`` / ``max_dy`` bound
    modifications of a nominal plan, which the MPC does not have. ``warm_start`` hands DAQP the previous
    solution of the same support pattern (no measurable gain at this size; kept for larger horizons).
    """

    com_height: float = 0.26  # [m] z_c
    gravity: float = 9.81  # [m/s^2]
    sample_time: float = 0.1  # [s] T
    horizon: int = 16  # N samples
    control_dt: float = 0.01  # [s] control tick (the QP is re-solved every tick)
    w_velocity: float = 1.0  # a [1/(m/s)^2]
    w_zmp: float = 10.0  # b [1/m^2]
    w_jerk: float = 1e-5  # g [1/(m/s^3)^2]
    sole: SoleRectangle = field(default_factory=SoleRectangle)
    limits: StepLimits = field(default_factory=lambda: StepLimits(max_length=0.10))
    optimize_footsteps: bool = True  # False: footsteps fixed to the plan (MPC without step adjustment)
    freeze_before_touchdown: float = 0.0  # [s] the swing foot is fixed this close to landing (Herdt: 0)
    solver: str = "daqp"
    warm_start: bool = True

    def __post_init__(self) -> None:
        check_range("MpcParams.com_height", self.com_height, lo=0.0, lo_open=True, unit="m")
        check_range("MpcParams.gravity", self.gravity, lo=0.0, lo_open=True, unit="m/s^2")
        check_range("MpcParams.sample_time", self.sample_time, lo=0.0, lo_open=True, unit="s")
        check_range("MpcParams.horizon", self.horizon, lo=1)
        check_range("MpcParams.control_dt", self.control_dt, lo=0.0, hi=self.sample_time, lo_open=True, unit="s")
        for name in ("w_velocity", "w_zmp"):
            check_range(f"MpcParams.{name}", getattr(self, name), lo=0.0)
        check_range("MpcParams.w_jerk", self.w_jerk, lo=0.0, lo_open=True)
        check_choice("MpcParams.solver", self.solver, ("daqp", "proxqp", "osqp"))
        check_range("MpcParams.freeze_before_touchdown", self.freeze_before_touchdown, lo=0.0, unit="s")

    @property
    def omega(self) -> float:
        return math.sqrt(self.gravity / self.com_height)


def jerk_model(dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of the triple integrator for a jerk held over ``dt``: x+ = A x + B u."""
    a = np.array([[1.0, dt, dt**2 / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    b = np.array([dt**3 / 6, dt**2 / 2, dt])
    return a, b


@dataclass(frozen=True)
class Prediction:
    """Prediction matrices over the horizon (identical for both planes)."""

    pvs: np.ndarray  # (N, 3) velocity from the initial state
    pvu: np.ndarray  # (N, N) velocity from the jerks
    pzs: np.ndarray  # (N, 3) ZMP from the initial state
    pzu: np.ndarray  # (N, N) ZMP from the jerks


def build_prediction(p: MpcParams) -> Prediction:
    """Stack ``x_j = A^j x + sum_{i<j} A^(j-1-i) B u_i`` for the velocity and the ZMP rows."""
    n = int(p.horizon)
    a, b = jerk_model(p.sample_time)
    cz = np.array([1.0, 0.0, -p.com_height / p.gravity])
    cv = np.array([0.0, 1.0, 0.0])
    pvs, pzs = np.zeros((n, 3)), np.zeros((n, 3))
    pvu, pzu = np.zeros((n, n)), np.zeros((n, n))
    powers = [np.eye(3)]
    for _ in range(n):
        powers.append(a @ powers[-1])
    for j in range(1, n + 1):
        pvs[j - 1], pzs[j - 1] = cv @ powers[j], cz @ powers[j]
        for i in range(j):
            col = powers[j - 1 - i] @ b
            pvu[j - 1, i], pzu[j - 1, i] = cv @ col, cz @ col
    return Prediction(pvs, pvu, pzs, pzu)


@dataclass(frozen=True, eq=False)
class PatternQp:
    """QP matrices for one support pattern (built once, reused every tick the pattern recurs).

    ``w = (U, F)``; cost ``1/2 w' H w + g' w`` with ``g = kx x + kv v_cmd + kz r``, where ``r`` (N,) is
    the constant part of the ZMP target per sample (the sole centre offset on a free footstep, the
    absolute target on a fixed one); constraints ``G w <= h`` with rows ``[Gz; -Gz; D; -D]``.
    """

    pattern: tuple[int, ...]  # support footstep at each sample, relative to the current one
    first_free: int  # relative index of the first footstep that is a decision variable
    hess: np.ndarray  # (N+m, N+m)
    kx: np.ndarray  # (N+m, 3)
    kv: np.ndarray  # (N+m,)
    kz: np.ndarray  # (N+m, N)
    g_matrix: np.ndarray  # (2N+2m, N+m)
    uf: np.ndarray  # (N, m) selection of the free footsteps

    @cached_property
    def supports(self) -> tuple[int, ...]:
        """The distinct support footsteps of the pattern, in order."""
        return tuple(sorted(set(self.pattern)))

    @cached_property
    def support_of_sample(self) -> np.ndarray:
        """Index into :attr:`supports` for every sample."""
        return np.array([self.supports.index(s) for s in self.pattern])

    @property
    def n_steps(self) -> int:
        """m, the number of footstep positions optimised."""
        return self.uf.shape[1]

    @cached_property
    def reduced(self) -> tuple[np.ndarray, np.ndarray]:
        """Hessian and ZMP rows in ``U`` alone, for footsteps fixed to the plan.

        Contiguous copies on purpose: DAQP (through qpsolvers 4.13) misreads sliced, non-contiguous
        matrices and reports the problem as non-convex.
        """
        n = len(self.pattern)
        return (np.ascontiguousarray(self.hess[:n, :n]), np.ascontiguousarray(self.g_matrix[: 2 * n, :n]))


def build_pattern_qp(pattern: tuple[int, ...], first_free: int, pred: Prediction, p: MpcParams) -> PatternQp:
    """Hessian, gradient maps and constraint matrix for one support pattern."""
    n = len(pattern)
    m = max(0, max(pattern) - first_free + 1)
    uf = np.zeros((n, m))
    for j, s in enumerate(pattern):
        if s >= first_free:
            uf[j, s - first_free] = 1.0
    a, b, g = p.w_velocity, p.w_zmp, p.w_jerk
    huu = a * pred.pvu.T @ pred.pvu + b * pred.pzu.T @ pred.pzu + g * np.eye(n)
    huf = -b * pred.pzu.T @ uf
    hess = np.block([[huu, huf], [huf.T, b * uf.T @ uf]])
    kx = np.vstack([a * pred.pvu.T @ pred.pvs + b * pred.pzu.T @ pred.pzs, -b * uf.T @ pred.pzs])
    kv = np.concatenate([-a * pred.pvu.T @ np.ones(n), np.zeros(m)])
    kz = np.vstack([-b * pred.pzu.T, b * uf.T])
    gz = np.hstack([pred.pzu, -uf])
    diff = np.zeros((m, n + m))
    for k in range(m):
        diff[k, n + k] = 1.0
        if k > 0:
            diff[k, n + k - 1] = -1.0
    return PatternQp(pattern, first_free, hess, kx, kv, kz, np.vstack([gz, -gz, diff, -diff]), uf)
