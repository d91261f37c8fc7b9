"""Measured ZMP from the feet's force-sensitive resistors (FSRs).

Each FSR j measures a normal force f_j >= 0 at a known point of its sole, p_j (world, from the reconstructed
base). On flat ground the ZMP is the centre of pressure of all vertical contact forces, so

    CoP_foot = sum_j f_j p_j / sum_j f_j                                  (per foot, its FSRs)
    ZMP      = (F_L CoP_L + F_R CoP_R) / (F_L + F_R),   F = sum_j f_j      (both feet)

which equals the force-weighted mean of all eight FSR points. Readings below zero (sensor noise) are clipped
to zero: an FSR cannot pull. A foot whose total force is below ``min_force`` has no CoP (it is in the air);
with both feet below it the robot is airborne (or falling) and there is no ZMP: the measurement says so
explicitly (``zmp is None``) rather than returning a meaningless number.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walker.errors import ConfigError
from walker.frozen import frozen_result, make


@frozen_result  # built by measure_zmp_clipped
@dataclass(frozen=True)
class FootPressure:
    """Total FSR force of one foot and its centre of pressure (world), if loaded."""

    force: float  # [N]
    cop: np.ndarray | None  # [m] (3,), None below the contact threshold

    @property
    def in_contact(self) -> bool:
        return self.cop is not None


@frozen_result  # built by measure_zmp_clipped
@dataclass(frozen=True)
class ZMPMeasurement:
    """The measured ZMP (world x, y) and its ingredients."""

    zmp: np.ndarray | None  # [m] (2,), None when no foot carries load
    left: FootPressure
    right: FootPressure

    @property
    def total_force(self) -> float:
        return self.left.force + self.right.force

    @property
    def in_contact(self) -> bool:
        return self.zmp is not None


def _clipped(forces: np.ndarray, points: np.ndarray) -> np.ndarray:
    """FSR readings [N] clipped at zero, one per FSR position."""
    f = np.maximum(np.asarray(forces, dtype=float), 0.0)
    if f.shape != (points.shape[0],):
        raise ConfigError(f"got {f.size} FSR readings for {points.shape[0]} FSR positions")
    return f


def measure_zmp(
    forces_left: np.ndarray,
    forces_right: np.ndarray,
    p_world_fsr_left: np.ndarray,
    p_world_fsr_right: np.ndarray,
    min_force: float = 1.0,
) -> ZMPMeasurement:
    """ZMP from FSR forces [N] and the FSR world positions [m] (rows in the order of the readings)."""
    points_l = np.asarray(p_world_fsr_left, dtype=float).reshape(-1, 3)
    points_r = np.asarray(p_world_fsr_right, dtype=float).reshape(-1, 3)
    f_l, f_r = _clipped(forces_left, points_l), _clipped(forces_right, points_r)
    return measure_zmp_clipped(f_l, f_r, points_l, points_r, float(f_l.sum()), float(f_r.sum()), min_force)


def measure_zmp_clipped(
    f_left: np.ndarray,
    f_right: np.ndarray,
    p_world_fsr_left: np.ndarray,
    p_world_fsr_right: np.ndarray,
    force_left: float,
    force_right: float,
    min_force: float = 1.0,
) -> ZMPMeasurement:
    """:func:`measure_zmp` for readings already clipped at zero: float arrays (n,) matching the (n, 3) point
    arrays, whose sums ``force_left = float(f_left.sum())`` and ``force_right`` the caller has (the estimator
    needs them for the support tracker). The same numbers, without repeating the clip, the sums and the checks.

    Each foot's CoP is its moment sum_j f_j p_j over its force; the ZMP is both feet's moments over the total force,
    defined even when one foot is below ``min_force``."""
    m_l = f_left @ p_world_fsr_left
    m_r = f_right @ p_world_fsr_right
    cop_l = m_l / force_left if force_left >= min_force and force_left > 0.0 else None
    cop_r = m_r / force_right if force_right >= min_force and force_right > 0.0 else None
    left = make(FootPressure, {"force": force_left, "cop": cop_l})
    right = make(FootPressure, {"force": force_right, "cop": cop_r})
    F = force_left + force_right
    zmp = ((m_l + m_r) / F)[:2] if F >= min_force and F > 0.0 else None
    return make(ZMPMeasurement, {"zmp": zmp, "left": left, "right": right})


def split_force_over_fsrs(force: float, cop: np.ndarray, points: np.ndarray) -> np.ndarray:
    """FSR readings [N] that sum to ``force`` and put the centre of pressure at ``cop`` (the CoP's inverse).

    For a simulator that knows each foot's contact force and centre of pressure (e.g. MuJoCo's per-foot
    contact sensor) and emulates the FSRs from them, so that the FSR-measured CoP equals the contact CoP
    wherever the latter lies inside the FSRs' polygon. With n >= 3 FSR points p_j (sole frame or world, x-y),
    the weights w solve, closest to the even split w_j = 1/n,

        min |w - 1/n|^2   s.t.   sum_j w_j p_j = cop,   sum_j w_j = 1,

    whose solution w = 1/n + A^T (A A^T)^-1 (b - A 1/n), A = [p^T; 1^T], is used when it is nonnegative (the
    CoP well inside the polygon). Otherwise (near or beyond an edge) the nonnegative least-squares weights are
    used: the CoP is then the closest point of the polygon, as on a real foot whose sensors cannot report a
    pressure centre outside themselves.

    Args:
        force: [N] total normal force of the foot (>= 0).
        cop: [m] (2,) centre of pressure, in the frame of ``points``.
        points: [m] (n, 2) or (n, 3) FSR positions (only x and y are used).
    """
    from scipy.optimize import nnls

    P = np.asarray(points, dtype=float)[:, :2]
    n = P.shape[0]
    if n < 3:
        raise ConfigError(f"split_force_over_fsrs needs at least 3 FSR points, got {n}")
    if not force > 0.0:
        return np.zeros(n)
    A = np.vstack([P.T, np.ones(n)])
    b = np.array([float(cop[0]), float(cop[1]), 1.0])
    w0 = np.full(n, 1.0 / n)
    w = w0 + A.T @ np.linalg.solve(A @ A.T, b - A @ w0)
    if np.any(w < 0.0):
        w, _ = nnls(A, b)
        w /= w.sum()
    return float(force) * w
