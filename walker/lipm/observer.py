"""The observer of paper eqs. 12-14, its gain, and its form for measurements that are d frames old.

Eq. 14: x_hat(k+1) = A0 x_hat(k) + L [y(k) - Cm x_hat(k)] + b u(k), with y = (measured CoM, measured ZMP). The
gain L is the LQR gain of the dual system, L = dlqr(A0^T, Cm^T, Ql, Ro)^T, i.e. L = A0 S Cm^T (Ro + Cm S
Cm^T)^-1 with S the stabilising solution of the filter Riccati equation; the estimation error then evolves with
A0 - L Cm.

**Delayed measurements** (:class:`Observer` with ``delay = d``). A sensor record that is d frames old describes
the state of frame k - d. The observer therefore runs on the delayed time line and predicts the current state
through the inputs already sent (a Smith predictor):

    x_obs(k - d + 1) = A0 x_obs(k - d) + L delta + b u(k - d),      delta = y(k - d) - Cm x_obs(k - d)
    x_hat(k)         = A0^(d-1) x_obs(k - d + 1) + sum_j A0^(d-1-j) b u(k - d + j),  j = 1 .. d - 1

so the estimation error decays with eig(A0 - L Cm) as without delay. (Comparing y(k - d) with a stored
x_hat(k - d) and correcting x_hat(k) instead closes a loop around the delay that diverges with the paper's
gains.) The correction of the current state is e_now = A0^(d-1) L delta; it enters x_hat(k), the state of frame
T + 1 with T = k - 1. With d = 0 this is exactly eq. 14: e(k) = L delta(k) enters x_hat(k + 1), T = k.

Both planes at once: states are (3, P) arrays, rows (c, dc/dt, p), columns the planes; inputs (P,).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from walker.errors import ConfigError
from walker.frozen import frozen_result, make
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


@frozen_result  # built by Observer.apply
@dataclass(frozen=True)
class Correction:
    """What one measurement did to the observer (module docstring).

    ``e`` = L delta on the observer's own time line; ``e_now`` the change of the current state it causes, which
    enters the state of frame ``T + 1`` (``T = k - 1`` with a delay, ``T = k`` without); ``delta`` the
    measurement error y - Cm x_obs (zeros when there was no measurement).
    """

    delta: np.ndarray  # (2, P)
    e: np.ndarray  # (3, P)
    e_now: np.ndarray  # (3, P)
    T: int  # [frames] the frame of the error in the paper's eq. 15

    @property
    def measured(self) -> bool:
        """Whether the correction changed the state (a non-zero correction)."""
        return bool(np.any(self.e))


class Observer:
    """Eq. 14 with measurements ``delay`` frames old (module docstring). Per frame k: :meth:`correct` with the
    measurement (or :meth:`predict` without one), then :meth:`advance` with the input the controller computed
    from :attr:`x_hat`.

    Args:
        lipm: the cart-table model (A0, b).
        L: (3, 2) observer gain (:func:`observer_gain`).
        delay: [frames] age d of the measurements, >= 0.
        x0: (3, P) initial state (the observer starts with no error and zero past inputs).
    """

    def __init__(self, lipm: LipmParams, L: np.ndarray, delay: int, x0: np.ndarray) -> None:
        if isinstance(delay, bool) or not isinstance(delay, int | np.integer) or delay < 0:
            raise ConfigError(f"observer delay = {delay!r}; valid range is integers >= 0 frames")
        L = np.asarray(L, dtype=float)
        if L.shape != (3, 2):
            raise ConfigError(f"observer gain L must have shape (3, 2), got {L.shape}")
        model = cart_table(lipm)
        self.A0, self.b, self.Cm, self.L = model.A0, model.b, model.Cm, L
        self.delay = int(delay)
        self.k = 0
        self.x_hat = np.array(x0, dtype=float)  # x_hat(k), the current state
        if self.x_hat.ndim != 2 or self.x_hat.shape[0] != 3:
            raise ConfigError(f"observer x0 must have shape (3, planes), got {self.x_hat.shape}")
        self.x_obs = self.x_hat.copy()  # x_obs(k - d), the state the measurements describe
        planes = self.x_hat.shape[1]
        self._inputs: deque[np.ndarray] = deque([np.zeros(planes)] * self.delay, maxlen=max(self.delay, 1))
        self._A_pred = np.linalg.matrix_power(self.A0, max(self.delay - 1, 0))
        self._zeros = np.zeros_like(self.x_hat)
        self._zeros.setflags(write=False)
        self._pending = self._zeros  # without a delay: e(k), entering x_hat(k + 1) (replaced, never written)
        self._b2 = self.b[2]

    @property
    def inputs(self) -> tuple[np.ndarray, ...]:
        """The last d inputs u(k - d .. k - 1), oldest first (none without a delay)."""
        return tuple(u.copy() for u in self._inputs) if self.delay else ()

    def error(self, com: np.ndarray, zmp: np.ndarray) -> np.ndarray:
        """delta (2, P) = y - Cm x_obs for a measured CoM and ZMP, rows (P,)."""
        if self.x_obs.shape[1] == 2 and np.shape(com) == np.shape(zmp) == (2,):  # both planes: on floats
            (c0, c1), (p0, p1) = np.asarray(com, dtype=float).tolist(), np.asarray(zmp, dtype=float).tolist()
            (o0, o1), _, (o2, o3) = self.x_obs.tolist()
            return np.array([[c0 - o0, c1 - o1], [p0 - o2, p1 - o3]])
        return np.array([np.asarray(com, dtype=float) - self.x_obs[0], np.asarray(zmp, dtype=float) - self.x_obs[2]])

    def correct(self, delta: np.ndarray) -> Correction:
        """Apply the measurement error ``delta`` (2, P) of frame k - d: the correction e = L delta."""
        delta = np.asarray(delta, dtype=float)
        return self.apply(self.L @ delta, delta)

    def apply(self, e: np.ndarray, delta: np.ndarray | None = None) -> Correction:
        """Apply a correction ``e`` (3, P) of the state on the delayed time line, as a measurement error ``delta``
        would (:meth:`correct`; ``delta`` is only recorded, zeros if not given). A correction that no measurement
        makes (a velocity error alone, say) is what a diagnostic replays through the controller."""
        e = np.asarray(e, dtype=float)
        if delta is None:
            delta = np.zeros((2, e.shape[1]))
        if not self.delay:
            self._pending = e
            return make(Correction, {"delta": delta, "e": e, "e_now": e, "T": self.k})
        A0, b2 = self.A0, self._b2
        x = A0 @ self.x_obs + e
        inputs = iter(self._inputs)
        x[2] += b2 * next(inputs)
        self.x_obs = x
        for u in inputs:
            x = A0 @ x
            x[2] += b2 * u
        self.x_hat = x
        return make(Correction, {"delta": delta, "e": e, "e_now": self._A_pred @ e, "T": self.k - 1})

    def predict(self) -> Correction:
        """A frame without a measurement: the delayed time line moves on by the model alone."""
        return self.correct(np.zeros((2, self.x_hat.shape[1])))

    def advance(self, u: np.ndarray) -> np.ndarray:
        """x_hat(k + 1) = A0 x_hat(k) + b u(k) (+ e(k) without a delay); returns it and moves on to frame k + 1."""
        u = np.array(u, dtype=float)
        x = self.A0 @ self.x_hat + self._pending
        x[2] += self._b2 * u
        self._pending = self._zeros
        if self.delay:
            self._inputs.append(u)
        else:
            self.x_obs = x
        self.x_hat = x
        self.k += 1
        return x
