"""The discrete cart-table model (paper eqs. 1-4, 12).

State x = (c, dc/dt, p): CoM position, CoM velocity, ZMP; input u = dp/dt. One plane; the walker runs two of
them (x and y) with the same matrices. Eq. 4 integrates the LIPM with the explicit Euler rule
c(k+1) = c + dt dc, dc(k+1) = dc + dt (g/c_z)(c - p), p(k+1) = p + dt u.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walker.lipm.params import LipmParams


@dataclass(frozen=True)
class CartTable:
    """x(k+1) = A0 x(k) + b u(k), p(k) = C x(k), y(k) = Cm x(k) (eqs. 2-4, 12-13)."""

    A0: np.ndarray  # (3, 3)
    b: np.ndarray  # (3,) = (0, 0, dt)
    C: np.ndarray  # (3,) = (0, 0, 1), selects the ZMP
    Cm: np.ndarray  # (2, 3), selects the measured CoM position and ZMP


def cart_table(lipm: LipmParams) -> CartTable:
    """The matrices of eqs. 3, 4 and 12 for ``lipm``."""
    dt, w2 = lipm.dt, lipm.omega**2
    A0 = np.array([[1.0, dt, 0.0], [w2 * dt, 1.0, -w2 * dt], [0.0, 0.0, 1.0]])
    b = np.array([0.0, 0.0, dt])
    C = np.array([0.0, 0.0, 1.0])
    Cm = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    for m in (A0, b, C, Cm):
        m.setflags(write=False)
    return CartTable(A0=A0, b=b, C=C, Cm=Cm)
