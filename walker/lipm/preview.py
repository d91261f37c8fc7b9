"""Preview control of the cart-table model (paper eqs. 5-11).

Building: :func:`preview_gains` solves the discrete Riccati equation (eq. 11) of the augmented system of eq. 7
and returns the integral gain G_I, state gain G_x and preview gains G_d(0..N) (eqs. 8-9) with the closed-loop
matrix A_c (eq. 10). Running: :class:`PreviewController` evaluates eq. 6 for both planes at once, with the
paper's signs,

    u(k) = -G_I sum_{i=0}^{k} [C x(i) - p_ref(i)] - G_x x(k) - sum_{j=0}^{N} G_d(j) p_ref(k + 1 + j).

Preview timing. Eq. 6 as printed multiplies G_d(j) with p_ref(k + j). The controller that minimises J
(eq. 5), the incremental LQR of eqs. 7-11, has its first preview gain, -G_I, on p_ref(k + 1): u(k) first moves
the ZMP at k + 1, so the preview starts there. The printed index looks like a transcription that lost this
offset (a 1-based array, G_d(1) = -G_I on p_ref(k + 1), would explain it). walker implements the minimiser.
Read literally, eq. 6 lags the reference by one frame: it tracks the paper's walks far worse than the minimiser, and
after a reference step its ZMP error decays only with the pendulum's stable pole (tests/lipm/test_preview.py runs
the literal form; the numbers: docs/lipm.md). The window passed to :meth:`PreviewController.step` therefore holds N
+ 2 values, p_ref(k .. k + 1 + N): the first for the integral term, the rest for the preview term.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from walker.errors import ConfigError
from walker.lipm.cart_table import CartTable, cart_table
from walker.lipm.params import LipmParams, PreviewWeights


@dataclass(frozen=True)
class PreviewGains:
    """Gains of eq. 6 and the matrices they came from (all arrays read-only)."""

    lipm: LipmParams
    weights: PreviewWeights
    GI: float  # [1/s] integral gain (eq. 8), on sum [C x(i) - p_ref(i)] in [m]
    Gx: np.ndarray  # (3,) [1/s, 1, 1/s] state gain (eq. 8) on (c, dc/dt, p)
    Gd: np.ndarray  # (N + 1,) [1/s] preview gains (eq. 9), Gd[0] == -GI
    P: np.ndarray  # (4, 4) solution of eq. 11
    Ac: np.ndarray  # (4, 4) closed-loop matrix of the augmented system (eq. 10)
    A: np.ndarray  # (4, 4) augmented system matrix [I, F] (eq. 7)
    B: np.ndarray  # (4,) augmented input vector [Cb; b] (eq. 7)
    Q: np.ndarray  # (4, 4) diag(Qe, C^T Qx C) (eq. 7)
    model: CartTable

    @property
    def horizon(self) -> int:
        return self.weights.horizon

    def riccati_residual(self) -> float:
        """Relative residual ||rhs(P) - P||_F / ||P||_F of eq. 11."""
        A, B, P, Q, R = self.A, self.B[:, None], self.P, self.Q, self.weights.R
        gain = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
        rhs = A.T @ P @ A - A.T @ P @ B @ gain + Q
        return float(np.linalg.norm(rhs - P) / np.linalg.norm(P))


def preview_gains(lipm: LipmParams, weights: PreviewWeights) -> PreviewGains:
    """Gains of the preview controller (eqs. 7-10) from the Riccati solution of eq. 11.

    The augmented state is (tracking error, incremental cart-table state); A = [[1, C A0], [0, A0]],
    B = [C b; b], Q = diag(Qe, C^T Qx C), R scalar.
    """
    if not isinstance(lipm, LipmParams):
        raise ConfigError(f"preview_gains: lipm must be a LipmParams, got {type(lipm).__name__}")
    if not isinstance(weights, PreviewWeights):
        raise ConfigError(f"preview_gains: weights must be a PreviewWeights, got {type(weights).__name__}")
    m = cart_table(lipm)
    A0, b, C = m.A0, m.b, m.C
    I4 = np.array([1.0, 0.0, 0.0, 0.0])
    F = np.vstack([C @ A0, A0])
    A = np.column_stack([I4, F])
    B = np.concatenate([[C @ b], b])
    Q = np.zeros((4, 4))
    Q[0, 0] = weights.Qe
    Q[1:, 1:] = np.outer(C, C) * weights.Qx
    R = weights.R
    P = scipy.linalg.solve_discrete_are(A, B[:, None], Q, np.array([[R]]))
    P = 0.5 * (P + P.T)
    scale = 1.0 / (R + B @ P @ B)
    GI = scale * (B @ P @ I4)
    Gx = scale * (B @ P @ F)
    K = np.concatenate([[GI], Gx])
    Ac = A - np.outer(B, K)
    Gd = np.empty(weights.horizon + 1)
    X = P @ I4  # (Ac^T)^j P I, j = 0, 1, ...
    for j in range(weights.horizon + 1):
        Gd[j] = -scale * (B @ X)
        X = Ac.T @ X
    for arr in (Gx, Gd, P, Ac, A, B, Q):
        arr.setflags(write=False)
    return PreviewGains(lipm=lipm, weights=weights, GI=float(GI), Gx=Gx, Gd=Gd, P=P, Ac=Ac, A=A, B=B, Q=Q, model=m)


class PreviewController:
    """Eq. 6 for P planes in parallel (shared gains), as a pure function of its arguments.

    Arrays: state ``x`` (3, P) with rows (c, dc/dt, p); ``integral`` (P,) the running sum
    sum_{i<k} [C x(i) - p_ref(i)]; ``window`` (N + 2, P) the references p_ref(k .. k + 1 + N).
    """

    __slots__ = ("GI", "Gd", "Gx", "horizon")

    def __init__(self, gains: PreviewGains) -> None:
        self.GI = gains.GI
        self.Gx = gains.Gx
        self.Gd = gains.Gd
        self.horizon = gains.horizon

    def rest_integral(self, x: np.ndarray, p_ref: np.ndarray) -> np.ndarray:
        """The integral that makes u = 0 for state ``x`` under a constant reference ``p_ref`` (P,).

        Eq. 6 is the sum of the incremental LQR law from an all-zero past; a walk that starts at rest
        somewhere else needs the integral such a past would have left, or the first frame kicks the ZMP.
        """
        return -(self.Gx @ x + self.Gd.sum() * p_ref) / self.GI

    def step(self, x: np.ndarray, integral: np.ndarray, window: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (u(k), sum_{i<=k} [C x(i) - p_ref(i)]) for frame k; nothing is modified in place."""
        integral = integral + (x[2] - window[0])
        u = -self.GI * integral - self.Gx @ x - self.Gd @ window[1:]
        return u, integral
