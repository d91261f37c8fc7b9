"""Closed-form lunges: the foot-placement modification of paper section 3 (eqs. 15-32).

An error e(T) = L delta(T) measured at frame T enters the observed state at T + 1 (eq. 14); the controller's
first reaction u(T + 1) sets the ZMP at T + 2. Eq. 15 asks that this ZMP deviate from the undisturbed run by
-C e(T) (the ZMP error that decelerates the CoM at once), and eq. 31 solves it for the size m of a constant
shift of the reference ZMP (eqs. 17-19):

    m = G_e(t) e(T),  G_e(t) = (C b sum G_d)^{-1} C (A0 + I - b G_I C - b G_x),  t in {3..N},

the sum running over the preview gains that act on the shifted frames.

Frame convention. ``Lunge.frame`` F is the first reference frame the shift applies to, and t = F - T
(eqs. 16-18: t counts from the frame where e is measured). The first reaction u(T + 1) previews frames
T + 2 .. T + 2 + N with G_d(0..N) (see walker.lipm.preview on the preview timing), so the shift enters it
through the gains on frames >= T + t, i.e. G_d(t - 2 .. N); that is the sum eq. 25 means, and eq. 31 becomes

    G_e(t) = (C b sum_{i=t-2}^{N} G_d(i))^{-1} C (A0 + I - b G_I C - b G_x),  t in {3..N}.

Read as printed (sum from t), eq. 15 is missed unless the shift starts two frames later;
tests/lipm/test_lunge.py shows that too. t >= 3 keeps the integral term of u(T + 1) and the frame T + 2 (in
eq. 15 itself) unmodified, as the paper argues for t_0 = 3; t <= N keeps the shift inside the preview.

Which undisturbed run. In eqs. 29-30 every term without e or m cancels, so x(T + 2) in eq. 15 is the run with
neither the error nor the modification: the undisturbed run on the *original* reference. (An undisturbed run
on the modified reference would know the shift in advance and already differ before T.) The section-4 claim is
the other comparison: after T + 2 the disturbed run with lunges should follow the undisturbed run on the
modified reference. It does so to a small fraction of the deviation without lunges (tests/lipm/test_lunge.py,
docs/lipm.md); what remains is mostly that baseline's foreknowledge, present before T as well, and it grows
with the distance to the lunge.

The variant ``"no_identity"`` drops the identity from eq. 31 and asks for zero ZMP deviation at T + 2 instead.

Splitting (end of section 3): the error is split over several lunges with weights alpha summing to 1; because
the preview term D of eq. 24 is linear, the shares m_j = G_e(t_j) alpha_j e add up. :class:`LungePlanner`
applies that to a list of lunges and, for objective 3 (a solution must always exist), moves a lunge that is
too soon, beyond the preview or at an ill-conditioned frame (the sum of the preview gains on the shifted
frames tends to zero near the end of the horizon) to the nearest usable frame, and records every such
fallback.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from walker.errors import ConfigError, check_choice, check_range
from walker.lipm.preview import PreviewGains

Variant = Literal["paper", "no_identity"]
VARIANTS: tuple[Variant, Variant] = ("paper", "no_identity")
T_MIN = 3  # first usable preview index (paper: t_0 = 3)


def _check_frame_int(field: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ConfigError(f"{field} must be an integer frame index, got {value!r}")
    return int(value)


def lunge_gain(gains: PreviewGains, t: int, variant: Variant = "paper") -> np.ndarray:
    """G_e(t) of eq. 31, shape (3,): the shift of the reference ZMP is m = G_e(t) @ e.

    Args:
        gains: preview gains (eqs. 8-9).
        t: first shifted frame relative to the frame T the error is measured at (the shift starts at T + t).
            Valid range 3..N.
        variant: ``"paper"`` (eq. 31, ZMP deviation -C e at T + 2) or ``"no_identity"`` (deviation 0 there).
    """
    check_choice("lunge_gain.variant", variant, VARIANTS)
    t = _check_frame_int("lunge_gain.t", t)
    check_range("lunge_gain.t", t, lo=T_MIN, hi=gains.horizon, unit="frames")
    return lunge_gain_table(gains, variant)[t].copy()


def lunge_gain_table(gains: PreviewGains, variant: Variant = "paper") -> np.ndarray:
    """G_e(t) for every t as rows of a (N + 1, 3) array; rows 0..2 are NaN (not usable)."""
    check_choice("lunge_gain_table.variant", variant, VARIANTS)
    dt = float(gains.model.C @ gains.model.b)
    table = np.full((gains.horizon + 1, 3), np.nan)
    table[T_MIN:] = _row(gains, variant)[None, :] / (dt * preview_tail_sums(gains)[T_MIN:, None])
    table.setflags(write=False)
    return table


def preview_tail_sums(gains: PreviewGains) -> np.ndarray:
    """For t = 0..N, sum_{i=max(t-2, 0)}^{N} G_d(i): the preview gains of u(T + 1) acting on frames >= T + t.

    This is the denominator of eq. 31 without C b; it tends to zero towards the end of the horizon.
    """
    tail = np.cumsum(gains.Gd[::-1])[::-1]  # tail[i] = sum_{j=i}^{N} G_d(j)
    return tail[np.maximum(np.arange(gains.horizon + 1) - 2, 0)]


@dataclass(frozen=True)
class Lunge:
    """A planned lunge: reference and footsteps shift from ``frame`` on, by ``weight`` of each error's fix."""

    frame: int  # [frames] first reference frame the modification applies to
    weight: float  # [-] alpha in [0, 1]; the weights of a plan sum to 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "frame", _check_frame_int("Lunge.frame", self.frame))
        check_range("Lunge.frame", self.frame, lo=0, unit="frames")
        object.__setattr__(self, "weight", check_range("Lunge.weight", self.weight, lo=0.0, hi=1.0))


class LungeShare(NamedTuple):
    """What the planner did with one lunge's share of one error (a tuple: cheap to make every tick)."""

    error_frame: int  # T, the frame the error was measured at
    lunge_index: int  # index into the planner's lunges; -1 if no lunge was left (objective-3 fallback)
    requested_frame: int  # the lunge's frame (or T + t_min for the fallback)
    frame: int  # the frame the shift was applied from (= T + t)
    t: int  # frame - error_frame, the t of G_e(t)
    alpha: float  # share of the error
    m: np.ndarray  # (P,) shift of the reference ZMP [m], one entry per plane
    fallback: str  # "" if the requested frame was used, else why it was moved


class LungePlanner:
    """Splits each measured error over the lunges still reachable, in order (paper end of section 3).

    An error measured at T is shared by the lunges with frame > T, in order: each takes its weight, the last
    one the remainder (so a lunge that is already under way hands its share to the later ones). A lunge with
    t < 3 (frame < T + 3), t > N, or an ill-conditioned G_e(t) (:func:`preview_tail_sums` below
    ``conditioning`` times its largest magnitude over t = 3..N) is moved to the nearest usable t (ties to the
    earlier). If no lunge is left, the whole error goes to the earliest usable frame. Every move is reported
    in :attr:`LungeShare.fallback`.
    """

    def __init__(
        self, gains: PreviewGains, lunges: Sequence[Lunge], variant: Variant = "paper", conditioning: float = 1e-2
    ) -> None:
        check_choice("LungePlanner.variant", variant, VARIANTS)
        check_range("LungePlanner.conditioning", conditioning, lo=0.0, hi=1.0, hi_open=True)
        lunges = tuple(lunges)
        for i, lunge in enumerate(lunges):
            if not isinstance(lunge, Lunge):
                raise ConfigError(f"lunges[{i}] must be a Lunge, got {type(lunge).__name__}")
        frames = [lg.frame for lg in lunges]
        if frames != sorted(frames) or len(set(frames)) != len(frames):
            raise ConfigError(f"lunges must have strictly increasing frames, got {frames}")
        if lunges and abs(sum(lg.weight for lg in lunges) - 1.0) > 1e-9:
            raise ConfigError(
                f"lunge weights must sum to 1, got {[lg.weight for lg in lunges]} "
                f"(sum {sum(lg.weight for lg in lunges):g})"
            )
        self.gains = gains
        self.lunges = lunges
        self.variant = variant
        self.conditioning = float(conditioning)
        self.table = lunge_gain_table(gains, variant)
        tail = np.abs(preview_tail_sums(gains)[T_MIN:])
        usable = np.flatnonzero(tail >= self.conditioning * tail.max()) + T_MIN
        self.usable_t = usable  # never empty: the best-conditioned t is always in it
        # nearest usable t for every requested t in 0..N (ties to the earlier one)
        req = np.arange(gains.horizon + 1)
        # plain lists: indexing them per tick is cheaper than indexing numpy arrays
        self._nearest = usable[np.argmin(np.abs(req[:, None] - usable[None, :]), axis=1)].tolist()
        self._frames = frames
        self._weights = [lg.weight for lg in lunges]
        self._rows = list(self.table)  # G_e(t) as separate (3,) arrays

    def _resolve(self, t: int) -> tuple[int, str]:
        N = self.gains.horizon
        if t < T_MIN:
            tt = self._nearest[0]
            return tt, f"t = {t} < {T_MIN} (too soon); moved to t = {tt}"
        if t > N:
            tt = self._nearest[N]
            return tt, f"t = {t} > N = {N} (beyond the preview); moved to t = {tt}"
        tt = self._nearest[t]
        if tt != t:
            return tt, (
                f"t = {t} ill-conditioned (|sum G_d| below {self.conditioning:g} of its maximum); moved to t = {tt}"
            )
        return t, ""

    def plan(self, T: int, e: np.ndarray) -> list[LungeShare]:
        """Shares of the error ``e`` (3, P) measured at frame ``T``; each shifts the reference from its
        frame on."""
        shares = []
        reachable = [i for i, f in enumerate(self._frames) if f > T]
        if not reachable:
            if not self.lunges:
                return []
            t, _ = self._resolve(T_MIN)
            reason = f"no lunge left after frame {T}; whole error moved to t = {t}"
            return [LungeShare(T, -1, T + T_MIN, T + t, t, 1.0, self._rows[t] @ e, reason)]
        remaining = 1.0
        for n, i in enumerate(reachable):
            alpha = remaining if n == len(reachable) - 1 else self._weights[i]
            remaining -= alpha
            frame = self._frames[i]
            t, reason = self._resolve(frame - T)
            m = alpha * (self._rows[t] @ e)
            shares.append(LungeShare(T, i, frame, T + t, t, alpha, m, reason))
        return shares


def _row(gains: PreviewGains, variant: Variant) -> np.ndarray:
    """C (A0 + I - b G_I C - b G_x) of eq. 31 (without the identity for ``"no_identity"``), (3,)."""
    check_choice("lunge variant", variant, VARIANTS)
    m = gains.model
    identity = 1.0 if variant == "paper" else 0.0
    dt = float(m.C @ m.b)
    return m.C @ m.A0 + identity * m.C - dt * gains.GI * m.C - dt * gains.Gx


def response_gain(gains: PreviewGains, response: np.ndarray, variant: Variant = "paper") -> np.ndarray:
    """(4,) gain G on a deviation (dI, c, dc/dt, p) for a modification of *any* effect on the reference: the lunge
    is m = G @ (dI, e), and eq. 15 holds.

    ``response`` (N + 2,) is what the modification, per unit of m, adds to the reference window of frame T + 1,
    p_ref(T + 1 .. T + N + 2). u(T + 1) sees it through its integral term (+G_I on the first entry) and its preview
    (G_d(j) on entry 1 + j), so eq. 15, C x(T + 2) - C x_0(T + 2) = -C e, gives

        m = [C (A0 + I - b G_I C - b G_x) e - C b G_I dI] / (C b [sum_j G_d(j) response(1 + j) - G_I response(0)]).

    The paper's step p^m = m from T + t (eqs. 17-18) has response 0 before T + t and 1 from it, and the
    denominator is then eq. 31's C b sum_{i>=t-2} G_d(i) (see the module docstring on the preview timing);
    ``dI`` is the deviation of the controller's integral sum_{i<=T} [C x(i) - p_ref(i)], zero for a fresh error
    (:func:`deviation_matrix`)."""
    response = np.asarray(response, dtype=float)
    N = gains.horizon
    if response.shape != (N + 2,):
        raise ConfigError(
            f"response_gain: response must have shape ({N + 2},) (the window of frame T + 1), got {response.shape}"
        )
    dt = float(gains.model.C @ gains.model.b)
    weighted = float(gains.Gd @ response[1:]) - gains.GI * float(response[0])
    if not abs(weighted) > 0.0:
        raise ConfigError("response_gain: the modification does not reach the preview (its G_d-weighted sum is 0)")
    return np.concatenate([[-dt * gains.GI], _row(gains, variant)]) / (dt * weighted)


def shape_response(gains: PreviewGains, t: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(N + 2,) the response of increments ``w`` (sum 1) from frames T + ``t`` on (each >= 3): over the window of
    frame T + 1, entry i is the sum of the increments at frames T + t_j <= T + 1 + i."""
    t = np.asarray(t, dtype=int)
    w = np.asarray(w, dtype=float)
    if t.shape != w.shape or t.ndim != 1 or t.size == 0:
        raise ConfigError(f"lunge_gain_profile: t {t.shape} and w {w.shape} must be equal non-empty 1-D arrays")
    if t.min() < T_MIN:
        raise ConfigError(f"lunge_gain_profile: t = {t.min()} < {T_MIN}; valid range is t >= {T_MIN}")
    if abs(w.sum() - 1.0) > 1e-9:
        raise ConfigError(f"lunge_gain_profile: increments w must sum to 1, got {w.sum():g}")
    frames = 1 + np.arange(gains.horizon + 2)  # window entry i is frame T + 1 + i
    return (w[None, :] * (frames[:, None] >= t[None, :])).sum(axis=1)


def lunge_gain_profile(
    gains: PreviewGains, t: np.ndarray, w: np.ndarray, variant: Variant = "paper", *, integral: bool = False
) -> np.ndarray:
    """G_e for a modification of a given shape: p^m = m w_j added from frame T + t_j on (w_j increments, sum 1);
    :func:`response_gain` of its :func:`shape_response`.

    Eqs. 24-25 only need the G_d-weighted sum of the modifier, so eq. 15 holds for any shape whose increments
    start at t >= 3. A ramp over a double support (the ZMP moving onto the shifted foot as the weight moves) is
    how a walker's reference follows a moved footstep; the paper's step is w = (1,) at t_0. Increments past the
    preview have no weight.

    Returns:
        (3,) gain on e, m = G @ e; with ``integral`` (4,) on (dI, e) (a deviation that is not fresh).
    """
    gain = response_gain(gains, shape_response(gains, t, w), variant)
    return gain if integral else gain[1:]


def deviation_matrix(gains: PreviewGains) -> np.ndarray:
    """(4, 4) propagation of a state deviation under the preview controller, one frame, reference unchanged.

    The deviation is D(T) = (dI(T - 1), dx(T)) of a run from the undisturbed one on the same reference: dx the
    state (c, dc/dt, p) as the controller sees it at frame T (after the observer's correction of the tick) and
    dI the integral sum_{i<T} [C x(i) - p_ref(i)] before frame T adds to it. By eq. 6 the deviation obeys
    dI(T) = dI(T - 1) + C dx(T), du(T) = -G_I dI(T) - G_x dx(T), dx(T + 1) = A0 dx(T) + b du(T): D(T + 1) = M D(T)
    with M = [[1, C], [-b G_I, A0 - b G_I C - b G_x]]. A correction the observer adds at T + 1 adds to dx(T + 1).
    """
    m = gains.model
    A0, b, C = m.A0, m.b, m.C
    M = np.zeros((4, 4))
    M[0, 0] = 1.0
    M[0, 1:] = C
    M[1:, 0] = -b * gains.GI
    M[1:, 1:] = A0 - np.outer(b, gains.GI * C + gains.Gx)
    M.setflags(write=False)
    return M
