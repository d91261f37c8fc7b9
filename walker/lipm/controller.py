"""One control tick of the observed preview walk, for both planes: preview (eq. 6), observer (eq. 14), lunges.

Order within frame k (this is what makes eq. 15 hold): u(k) is computed from x_hat(k) and the reference as
known before frame k's measurement; then the measured error delta(k) = y(k) - Cm x_hat(k) gives e(k) = L
delta(k), which enters x_hat(k + 1), and the lunge planner turns e(k) into reference shifts that the
controller sees from frame k + 1 on. ``ObservedPreviewController.step`` is the fast path (a handful of numpy
calls, arrays of shape (3, P)); :class:`ReferenceTick` is the same tick in plain Python loops, kept as the
test oracle and the benchmark baseline.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from walker.lipm.lunge import LungePlanner, LungeShare
from walker.lipm.preview import PreviewGains

TickResult = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[LungeShare]]


class ObservedPreviewController:
    """The tick, built once from gains, observer gain and an optional lunge planner.

    ``step(x_hat, integral, window, delta, frame)`` takes x_hat(k) (3, P), the running integral (P,), the
    reference window p_ref(k .. k + 1 + N) (N + 2, P), delta(k) (2, P) and k; it returns
    ``(u(k), x_hat(k+1), integral incl. frame k, e(k), shares)`` and modifies nothing. The caller adds each
    share's ``m`` to its reference from ``share.frame`` on (:func:`apply_shares`).
    """

    __slots__ = ("A0", "GI", "Gd", "Gx", "L", "dt", "planner")

    def __init__(self, gains: PreviewGains, L: np.ndarray, planner: LungePlanner | None = None) -> None:
        self.GI = gains.GI
        self.Gx = gains.Gx
        self.Gd = gains.Gd
        self.A0 = gains.model.A0
        self.dt = float(gains.model.b[2])
        self.L = np.asarray(L, dtype=float)
        self.planner = planner

    def step(
        self, x_hat: np.ndarray, integral: np.ndarray, window: np.ndarray, delta: np.ndarray, frame: int
    ) -> TickResult:
        integral = integral + (x_hat[2] - window[0])
        u = -self.GI * integral - self.Gx @ x_hat - self.Gd @ window[1:]
        e = self.L @ delta
        x_next = self.A0 @ x_hat + e
        x_next[2] += self.dt * u
        shares = self.planner.plan(frame, e) if self.planner is not None and delta.any() else []
        return u, x_next, integral, e, shares


def apply_shares(reference: np.ndarray, shares: Sequence[LungeShare]) -> None:
    """Add every share's shift to ``reference`` (frames x planes, modified in place) from its frame on."""
    for s in shares:
        reference[s.frame :] += s.m


class ReferenceTick:
    """The same tick as :meth:`ObservedPreviewController.step` in plain Python on nested lists (no numpy).

    Gains are converted to lists once at construction (building is not part of a tick); :meth:`step` returns
    ``(u, x_next, integral, e, shares)`` with shares as ``(frame, m per plane)`` pairs. The lunge rules are
    re-implemented from their description, so this also checks :class:`LungePlanner`.
    """

    def __init__(self, gains: PreviewGains, L: np.ndarray, planner: LungePlanner | None = None) -> None:
        self.GI = float(gains.GI)
        self.Gx = [float(v) for v in gains.Gx]
        self.Gd = [float(v) for v in gains.Gd]
        self.A0 = [[float(v) for v in row] for row in gains.model.A0]
        self.dt = float(gains.model.b[2])
        self.L = [[float(v) for v in row] for row in np.asarray(L)]
        self.planner = planner
        if planner is None:
            return
        N = gains.horizon
        Gd, dt = self.Gd, self.dt
        ident = 1.0 if planner.variant == "paper" else 0.0
        row = [-dt * self.Gx[0], -dt * self.Gx[1], 1.0 + ident - dt * self.GI - dt * self.Gx[2]]
        # sums[t]: the preview gains of u(T + 1) (frames T + 2 + i) acting on frames >= T + t
        sums = {t: sum(Gd[t - 2 :]) for t in range(3, N + 1)}
        best = max(abs(v) for v in sums.values())
        usable = [t for t in range(3, N + 1) if abs(sums[t]) >= planner.conditioning * best]
        self.nearest = [_nearest(usable, r) for r in range(N + 1)]
        self.Ge = {t: [r / (dt * sums[t]) for r in row] for t in range(3, N + 1)}
        self.frames = [lg.frame for lg in planner.lunges]
        self.weights = [lg.weight for lg in planner.lunges]
        self.N = N

    def step(
        self,
        x_hat: list[list[float]],
        integral: list[float],
        window: list[list[float]],
        delta: list[list[float]],
        frame: int,
    ) -> tuple[list[float], list[list[float]], list[float], list[list[float]], list[tuple[int, list[float]]]]:
        GI, Gx, Gd, A0, Lm, dt = self.GI, self.Gx, self.Gd, self.A0, self.L, self.dt
        P = len(integral)
        new_integral = [integral[p] + x_hat[2][p] - window[0][p] for p in range(P)]
        u = []
        for p in range(P):
            acc = -GI * new_integral[p]
            for r in range(3):
                acc -= Gx[r] * x_hat[r][p]
            for j in range(len(Gd)):
                acc -= Gd[j] * window[j + 1][p]
            u.append(acc)
        e = [[Lm[r][0] * delta[0][p] + Lm[r][1] * delta[1][p] for p in range(P)] for r in range(3)]
        x_next = [
            [A0[r][0] * x_hat[0][p] + A0[r][1] * x_hat[1][p] + A0[r][2] * x_hat[2][p] + e[r][p] for p in range(P)]
            for r in range(3)
        ]
        for p in range(P):
            x_next[2][p] += dt * u[p]
        shares: list[tuple[int, list[float]]] = []
        if self.planner is not None and self.frames and any(v != 0.0 for row in delta for v in row):
            reachable = [i for i, f in enumerate(self.frames) if f > frame]
            if not reachable:
                plan = [(self.nearest[3], 1.0)]
            else:
                plan, remaining = [], 1.0
                for n, i in enumerate(reachable):
                    alpha = remaining if n == len(reachable) - 1 else self.weights[i]
                    remaining -= alpha
                    plan.append((self.nearest[min(max(self.frames[i] - frame, 0), self.N)], alpha))
            for t, alpha in plan:
                g = self.Ge[t]
                shares.append(
                    (frame + t, [alpha * (g[0] * e[0][p] + g[1] * e[1][p] + g[2] * e[2][p]) for p in range(P)])
                )
        return u, x_next, new_integral, e, shares


def _nearest(usable: list[int], t: int) -> int:
    """The usable t closest to ``t``, ties to the earlier one."""
    best = usable[0]
    for s in usable:
        if abs(s - t) < abs(best - t):
            best = s
    return best
