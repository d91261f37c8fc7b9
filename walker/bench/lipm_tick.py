"""Cost of one LIPM control tick for both planes: observer (eq. 14) + preview (eq. 6) + lunge bookkeeping."""

from __future__ import annotations

from typing import Any

import numpy as np

from walker.bench.timing import stats, time_calls
from walker.lipm import (
    Lunge,
    LungePlanner,
    ObservedPreviewController,
    ReferenceTick,
    apply_shares,
    observer_gain,
    preview_gains,
)
from walker.lipm.paper_examples import LIPM, OBSERVER, PREVIEW, walk_plan
from walker.lipm.reference import reference_zmp

TITLE = "LIPM control tick (both planes, N = 100)"
DESCRIPTION = """\
One tick = observer update (eq. 14) + preview control (eq. 6) + lunge bookkeeping, for the x and y planes at
once. Both implementations run the same ticks side by side in this process: the fast path
(`walker.lipm.ObservedPreviewController.step` plus `apply_shares` on a numpy reference buffer) and the
plain-Python reference (`walker.lipm.ReferenceTick.step` plus a Python loop adding the shares to a
list-of-lists buffer), which the tests hold equal to the fast path. "with error" ticks measure a non-zero
error every tick, so the lunge planner splits it over two lunges (80 / 20) and both shares are added to the
reference; "no error" ticks skip the planner, as most ticks of a walk do."""
GOAL_US = 30.0


def _setup(with_error: bool):
    gains = preview_gains(LIPM, PREVIEW)
    L = observer_gain(LIPM, OBSERVER)
    ref = reference_zmp(walk_plan(), LIPM.dt, t_end=4.5)  # (451, 2): x and y
    N = gains.horizon
    buf = np.concatenate([ref, np.repeat(ref[-1:], N + 1, axis=0)])
    # the error is always measured at frame 9 900: both lunges are 25 and 60 frames ahead, as in Fig. 3
    planner = LungePlanner(gains, [Lunge(9_925, 0.8), Lunge(9_960, 0.2)])
    rng = np.random.default_rng(0)
    deltas = rng.normal(scale=1e-3, size=(64, 2, 2)) * (1.0 if with_error else 0.0)
    return gains, L, planner, ref, buf, deltas


def _fast(with_error: bool, n: int) -> np.ndarray:
    gains, L, planner, ref, buf, deltas = _setup(with_error)
    ctrl = ObservedPreviewController(gains, L, planner)
    N2 = gains.horizon + 2
    nf = len(ref)
    state = {"x": np.vstack([ref[0], np.zeros(2), ref[0]]), "i": np.zeros(2)}
    far = np.zeros((10_100, 2))  # the lunges' frames lie in this buffer

    def tick(i: int) -> None:
        k = i % nf
        _, state["x"], state["i"], _, shares = ctrl.step(state["x"], state["i"], buf[k : k + N2], deltas[i % 64], 9_900)
        if shares:
            apply_shares(far, shares)

    return time_calls(tick, n)


def _plain(with_error: bool, n: int) -> np.ndarray:
    gains, L, planner, ref, buf, deltas = _setup(with_error)
    slow = ReferenceTick(gains, L, planner)
    N2 = gains.horizon + 2
    nf = len(ref)
    buf_l = buf.tolist()
    deltas_l = deltas.tolist()
    x0 = [[ref[0, 0], ref[0, 1]], [0.0, 0.0], [ref[0, 0], ref[0, 1]]]
    state: dict[str, Any] = {"x": x0, "i": [0.0, 0.0]}
    far = [[0.0, 0.0] for _ in range(10_100)]

    def tick(i: int) -> None:
        k = i % nf
        _, state["x"], state["i"], _, shares = slow.step(
            state["x"], state["i"], buf_l[k : k + N2], deltas_l[i % 64], 9_900
        )
        for frame, m in shares:
            for row in far[frame:]:
                row[0] += m[0]
                row[1] += m[1]

    return time_calls(tick, n)


def run() -> str:
    rows = []
    verdicts = []
    for label, with_error in (("no error", False), ("with error + 2 lunges", True)):
        fast = stats(_fast(with_error, 20_000))
        plain = stats(_plain(with_error, 4_000))
        rows.append(
            f"| {label} | {fast[0]:.1f} | {fast[1]:.1f} | {plain[0]:.1f} | {plain[1]:.1f} | {plain[0] / fast[0]:.1f}x |"
        )
        verdicts.append(fast[0] <= GOAL_US)
    goal = "met" if all(verdicts) else "NOT met"
    return "\n".join(
        [
            DESCRIPTION,
            "",
            "| tick | fast median [us] | fast p99 [us] | plain-Python median [us] | plain-Python p99 [us] | speed-up |",
            "|---|---|---|---|---|---|",
            *rows,
            "",
            f"Goal: fast median <= {GOAL_US:g} us per tick for both planes: **{goal}**. 20 000 fast and 4 000 "
            "plain ticks per row, each timed on its own with the garbage collector off.",
        ]
    )
