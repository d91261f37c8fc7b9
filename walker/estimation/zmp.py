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


@dataclass(frozen=True)
class FootPressure:
    """Total FSR force of one foot and its centre of pressure (world), if loaded."""

    force: float  # [N]
    cop: np.ndarray | None  # [m] (3,), None below the contact threshold

    @property
    def in_contact(self) -> bool:
        return self.cop is not None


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


def _foot(forces: np.ndarray, points: np.ndarray, min_force: float) -> tuple[FootPressure, np.ndarray]:
    f = np.maximum(np.asarray(forces, dtype=float), 0.0)
    if f.shape != (points.shape[0],):
        raise ConfigError(f"got {f.size} FSR readings for {points.shape[0]} FSR positions")
    F = float(f.sum())
    moment = f @ points  # sum_j f_j p_j
    cop = moment / F if F >= min_force and F > 0.0 else None
    return FootPressure(F, cop), moment


def measure_zmp(
    forces_left: np.ndarray,
    forces_right: np.ndarray,
    p_world_fsr_left: np.ndarray,
    p_world_fsr_right: np.ndarray,
    min_force: float = 1.0,
) -> ZMPMeasurement:
    """ZMP from FSR forces [N] and the FSR world positions [m] (rows in the order of the readings)."""
    left, m_l = _foot(forces_left, np.asarray(p_world_fsr_left, dtype=float).reshape(-1, 3), min_force)
    right, m_r = _foot(forces_right, np.asarray(p_world_fsr_right, dtype=float).reshape(-1, 3), min_force)
    F = left.force + right.force
    zmp = None
    if F >= min_force and F > 0.0:
        # F_L CoP_L + F_R CoP_R = sum of f_j p_j over both feet, defined even when one foot is below threshold
        zmp = ((m_l + m_r) / F)[:2]
    return ZMPMeasurement(zmp, left, right)
