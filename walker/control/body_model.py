"""The walker's LIPM: the body without its feet, the feet as point masses on their planned trajectories.

The whole-body LIPM ties the ZMP to the whole-body CoM. When a foot swings forward the IK keeps that CoM on its
path by moving the upper body back, and the upper body (high) and the swing leg (low) accelerating in opposite
directions produce a ZMP swing the LIPM does not see. Modelling each foot as a point mass m_f at height h_f above
its sole, moving on the trajectory the plan fixes, and the LIPM as the body without the feet (m_b = M - 2 m_f,
CoM c_b at constant height), the moments of all masses about the ZMP give, per plane,

    p (M g + m_f sum_i zdd_i) = m_b g p_b + m_f sum_i [ x_i (g + zdd_i) - z_i xdd_i ]

with p_b = c_b - z_c / g cdd_b the body's LIPM ZMP, x_i a foot's coordinate and z_i its sole height + h_f. So the
body's LIPM tracks

    p_b,ref = (D p_ref - S) / (m_b g),     D = M g + m_f sum_i zdd_i,    S = m_f sum_i [x_i (g + zdd_i) - z_i xdd_i]

and the whole-body CoM the IK is given is (m_b c_b + m_f sum_i x_i) / M. D and S depend only on the feet, so they
are computed from the sampled feet trajectory (accelerations by central differences). With m_f = 0 this is the
plain whole-body LIPM and every conversion is the identity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walker.errors import check_range


@dataclass(frozen=True)
class FootMasses:
    """The three-mass model of the module docstring: conversions between the whole robot and the LIPM body.

    Arrays by frame: ``feet`` (n, 2, 3) sole positions (left, right), ``D`` (n,), ``S`` (n, 2) (x, y).
    """

    mass: float  # [kg] M, the whole robot
    foot_mass: float  # [kg] m_f, each foot
    height: float  # [m] h_f, the point mass above its sole
    gravity: float  # [m/s^2]
    dt: float  # [s] frame period of the samples

    def __post_init__(self) -> None:
        check_range("FootMasses.mass", self.mass, 0.0, lo_open=True, unit="kg")
        check_range("walker.foot_mass", self.foot_mass, 0.0, self.mass / 2.0, hi_open=True, unit="kg")
        check_range("walker.foot_mass_height", self.height, 0.0, unit="m")

    @property
    def body_mass(self) -> float:
        """[kg] m_b = M - 2 m_f."""
        return self.mass - 2.0 * self.foot_mass

    def terms(self, feet: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """D (n - 2,) and S (n - 2, 2) of the frames 1 .. n - 2 of ``feet`` (n, 2, 3): each needs its neighbours."""
        p = np.asarray(feet, dtype=float)
        acc = (p[2:] - 2.0 * p[1:-1] + p[:-2]) / (self.dt * self.dt)
        mid = p[1:-1]
        g, m_f = self.gravity, self.foot_mass
        zdd = acc[:, :, 2]
        z = mid[:, :, 2] + self.height
        D = self.mass * g + m_f * zdd.sum(axis=1)
        S = m_f * (mid[:, :, :2] * (g + zdd)[:, :, None] - z[:, :, None] * acc[:, :, :2]).sum(axis=1)
        return D, S

    def frame_terms(self, prev: list, mid: list, nxt: list) -> tuple[float, tuple[float, float]]:
        """:meth:`terms` of one frame, from the samples (left, right) of it and its neighbours as nested lists of
        floats ((2, 3) each): D and S (x, y), the same numbers by the same operations on floats (one frame is
        what a control tick adds; numpy's per-call cost is most of it on arrays this small)."""
        g, m_f, h, dt2 = self.gravity, self.foot_mass, self.height, self.dt * self.dt
        (plx, ply, plz), (prx, pry, prz) = prev
        (mlx, mly, mlz), (mrx, mry, mrz) = mid
        (nlx, nly, nlz), (nrx, nry, nrz) = nxt
        alx, aly, alz = (nlx - 2.0 * mlx + plx) / dt2, (nly - 2.0 * mly + ply) / dt2, (nlz - 2.0 * mlz + plz) / dt2
        arx, ary, arz = (nrx - 2.0 * mrx + prx) / dt2, (nry - 2.0 * mry + pry) / dt2, (nrz - 2.0 * mrz + prz) / dt2
        zl, zr = mlz + h, mrz + h
        gl, gr = g + alz, g + arz
        D = self.mass * g + m_f * (alz + arz)
        S = (
            m_f * ((mlx * gl - zl * alx) + (mrx * gr - zr * arx)),
            m_f * ((mly * gl - zl * aly) + (mry * gr - zr * ary)),
        )
        return D, S

    def frame_reference(self, ref: list[float], D: float, S: tuple[float, float]) -> tuple[float, float]:
        """:meth:`body_reference` of one frame on floats: ``ref`` (x, y), its D and S (x, y) (:meth:`frame_terms`)."""
        if not self.foot_mass:
            return ref[0], ref[1]
        w = self.body_mass * self.gravity
        return (D * ref[0] - S[0]) / w, (D * ref[1] - S[1]) / w

    def body_reference(self, ref: np.ndarray, D: np.ndarray, S: np.ndarray) -> np.ndarray:
        """The LIPM body's reference ZMP (n, 2) of the whole robot's ``ref`` (n, 2)."""
        if not self.foot_mass:
            return ref
        return (D[:, None] * ref - S) / (self.body_mass * self.gravity)

    def body_com(self, com: np.ndarray, feet: np.ndarray) -> np.ndarray:
        """The body's CoM (2,) from the whole robot's (2,) and the feet (2, 3)."""
        if not self.foot_mass:
            return np.asarray(com, dtype=float)[:2]
        (cx, cy), (fl, fr) = _xy(com), np.asarray(feet, dtype=float).tolist()
        m, m_f, m_b = self.mass, self.foot_mass, self.body_mass
        return np.array([(m * cx - m_f * (fl[0] + fr[0])) / m_b, (m * cy - m_f * (fl[1] + fr[1])) / m_b])

    def body_zmp(self, zmp: np.ndarray, D: float, S: np.ndarray) -> np.ndarray:
        """The body's ZMP (2,) from the whole robot's (2,) and the terms of its frame."""
        if not self.foot_mass:
            return np.asarray(zmp, dtype=float)[:2]
        (px, py), (sx, sy), w = _xy(zmp), _xy(S), self.body_mass * self.gravity
        return np.array([(D * px - sx) / w, (D * py - sy) / w])

    def whole_com(self, com: np.ndarray, feet: np.ndarray) -> np.ndarray:
        """The whole robot's CoM (2,) from the body's (2,) and the feet (2, 3)."""
        if not self.foot_mass:
            return np.asarray(com, dtype=float)
        (cx, cy), (fl, fr) = _xy(com), np.asarray(feet, dtype=float).tolist()
        m, m_f, m_b = self.mass, self.foot_mass, self.body_mass
        return np.array([(m_b * cx + m_f * (fl[0] + fr[0])) / m, (m_b * cy + m_f * (fl[1] + fr[1])) / m])

    def whole_zmp(self, zmp: np.ndarray, D: float, S: np.ndarray) -> np.ndarray:
        """The whole robot's ZMP (2,) from the body's (2,) and the terms of its frame."""
        if not self.foot_mass:
            return np.asarray(zmp, dtype=float)
        (px, py), (sx, sy), w = _xy(zmp), _xy(S), self.body_mass * self.gravity
        return np.array([(w * px + sx) / D, (w * py + sy) / D])


def _xy(v: np.ndarray) -> list[float]:
    """The first two entries of ``v`` as floats (the conversions run on floats: per entry the operations numpy
    would run on the (2,) arrays, without its per-call cost)."""
    return v[:2].tolist() if isinstance(v, np.ndarray) and v.dtype == np.float64 else [float(v[0]), float(v[1])]
