"""The observer of paper eqs. 12-14 and its gain.

x_hat(k+1) = A0 x_hat(k) + L [y(k) - Cm x_hat(k)] + b u(k)  (eq. 14), with y = (measured CoM, measured ZMP).
The gain L is the LQR gain of the dual system: L = dlqr(A0^T, Cm^T, Ql, Ro)^T, i.e.
L = A0 S Cm^T (Ro + Cm S Cm^T)^{-1} with S the stabilising solution of the filter Riccati equation. The
estimation error x - x_hat then evolves with A0 - L Cm.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from walker.errors import ConfigError
from walker.lipm.cart_table import cart_table
from walker.lipm.params import LipmParams, ObserverWeights


def observer_gain(lipm: LipmParams, weights: ObserverWeights) -> np.ndarray:
    """L (3, 2) of eq. 14; columns act on the CoM and the ZMP measurement error."""
    if not isinstance(lipm, LipmParams):
        raise ConfigError(f"observer_gain: lipm must be a LipmParams, got {type(lipm).__name__}")
    if not isinstance(weights, ObserverWeights):
        raise ConfigError(f"observer_gain: weights must be an ObserverWeights, got {type(weights).__name__}")
    m = cart_table(lipm)
    At, Bt = m.A0.T, m.Cm.T
    S = scipy.linalg.solve_discrete_are(At, Bt, weights.Ql, weights.Ro)
    K = np.linalg.solve(weights.Ro + Bt.T @ S @ Bt, Bt.T @ S @ At)  # dlqr(A0^T, Cm^T, Ql, Ro)
    L = np.ascontiguousarray(K.T)
    L.setflags(write=False)
    return L


def observer_error_matrix(lipm: LipmParams, L: np.ndarray) -> np.ndarray:
    """A0 - L Cm: the estimation error's dynamics under eq. 14."""
    m = cart_table(lipm)
    return m.A0 - np.asarray(L) @ m.Cm


def observer_update(
    A0: np.ndarray, b: np.ndarray, L: np.ndarray, x_hat: np.ndarray, u: np.ndarray, delta: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 14 for P planes: returns (x_hat(k+1), e(k) = L delta(k)); x_hat (3, P), u (P,), delta (2, P)."""
    e = L @ delta
    return A0 @ x_hat + e + np.outer(b, u), e
