"""The inputs of the paper's model-only examples (Figures 2 and 3, section 4), shared by the CLI and the
tests.

Timing. The paper gives the double supports of its Fig. 3 walk at 1.95 s and 2.3 s, which fixes a step period
of 0.35 s (the 1 s steps of its Fig. 4 belong to the multibody experiment). The plan below starts standing,
shifts the weight onto the right foot from 1.02 s to 1.25 s (after more than one preview length of standing,
so that the controller sees the whole walk enter its window and the start needs no ZMP excursion), then
walks with 0.35 s steps (0.1 s double support, 4 cm forward, feet 10 cm apart): double supports start at 1.25,
1.6, 1.95, 2.3, 2.65, ... s. After six steps the robot stands again (3.85 s); the run lasts 4.5 s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walker.gait.footsteps import Footstep, FootstepPlan, Side
from walker.lipm.lunge import Lunge
from walker.lipm.observer import observer_gain
from walker.lipm.params import LipmParams, ObserverWeights, PreviewWeights
from walker.lipm.preview import preview_gains
from walker.lipm.reference import ZmpShape, reference_zmp
from walker.lipm.simulate import ObservedWalkLog, simulate_observed_walk

LIPM = LipmParams(dt=0.01, com_height=0.26, gravity=9.81)
PREVIEW = PreviewWeights(horizon=100, Qe=1.0, Qx=0.0, R=1e-6)
OBSERVER = ObserverWeights(Ql=np.eye(3), Ro=np.eye(2))
SHAPE = ZmpShape(((-0.01, 0.0), (0.02, 0.0)))
DURATION = 4.5  # [s] simulated
STEP_PERIOD = 0.35  # [s]
DOUBLE_SUPPORT = 0.1  # [s]
FOOT_SEPARATION = 0.10  # [m] lateral distance between the feet
STEP_LENGTH = 0.04  # [m]

# (time [s], CoM error [m], ZMP error [m]): delta(t) = y - Cm x_hat
FIG2_ERRORS = {"com": ((1.77, 0.005, 0.0),), "zmp": ((1.77, 0.0, -0.05),)}
FIG3_ERRORS = ((1.70, -0.005, 0.0), (1.77, 0.0, 0.05), (1.85, 0.0, -0.02), (2.00, 0.003, 0.0), (2.05, -0.003, 0.0))
FIG3_LUNGES = ((1.95, 0.8), (2.30, 0.2))  # (time [s], weight)


def walk_plan(n_steps: int = 6) -> FootstepPlan:
    """Standing start, weight onto the right foot, then ``n_steps`` alternating steps, standing end."""
    half = FOOT_SEPARATION / 2
    start, first = 1.02, 1.25
    steps = [
        Footstep("right", 0.0, -half, 0.0, start, first, first - start),
        Footstep("left", 0.0, half, 0.0, first, first + STEP_PERIOD, DOUBLE_SUPPORT),
    ]
    t = first + STEP_PERIOD
    for i in range(n_steps):
        side: Side = "right" if i % 2 == 0 else "left"
        y = -half if side == "right" else half
        steps.append(Footstep(side, (i + 1) * STEP_LENGTH, y, 0.0, t, t + STEP_PERIOD, DOUBLE_SUPPORT))
        t += STEP_PERIOD
    return FootstepPlan.of(steps)


def frame(t: float, dt: float = LIPM.dt) -> int:
    return round(t / dt)


@dataclass(frozen=True)
class Example:
    """One run's inputs: lateral reference, measured errors, lunges."""

    name: str
    zmp_ref: np.ndarray  # [m] (frames,), lateral (y)
    com_err: np.ndarray  # [m]
    zmp_err: np.ndarray  # [m]
    lunges: tuple[Lunge, ...]


def _errors(n: int, errors: tuple[tuple[float, float, float], ...]) -> tuple[np.ndarray, np.ndarray]:
    com_err, zmp_err = np.zeros(n), np.zeros(n)
    for t, dc, dp in errors:
        com_err[frame(t)] += dc
        zmp_err[frame(t)] += dp
    return com_err, zmp_err


def lateral_reference() -> np.ndarray:
    return reference_zmp(walk_plan(), LIPM.dt, SHAPE, t_end=DURATION)[:, 1]


def fig2_examples() -> list[Example]:
    ref = lateral_reference()
    out = []
    for name, errs in FIG2_ERRORS.items():
        c, z = _errors(len(ref), errs)
        out.append(Example(f"{name}_error", ref, c, z, ()))
    return out


def fig3_examples(
    errors: tuple[tuple[float, float, float], ...] = FIG3_ERRORS,
    lunge_plan: tuple[tuple[float, float], ...] = FIG3_LUNGES,
) -> list[Example]:
    ref = lateral_reference()
    c, z = _errors(len(ref), errors)
    lunges = tuple(Lunge(frame(t), w) for t, w in lunge_plan)
    return [Example("without_lunges", ref, c, z, ()), Example("with_lunges", ref, c, z, lunges)]


@dataclass(frozen=True)
class ExampleRun:
    """An example's log with its undisturbed counterpart on the same (final) reference and on the original
    one."""

    example: Example
    log: ObservedWalkLog
    undisturbed_same_ref: ObservedWalkLog  # no error, the reference after all lunges known from the start
    undisturbed_original: ObservedWalkLog  # no error, no lunge


def run_example(example: Example) -> ExampleRun:
    gains = preview_gains(LIPM, PREVIEW)
    L = observer_gain(LIPM, OBSERVER)
    log = simulate_observed_walk(LIPM, gains, L, example.zmp_ref, example.com_err, example.zmp_err, example.lunges)
    z = np.zeros_like(example.zmp_ref)
    same = simulate_observed_walk(LIPM, gains, L, log.zmp_ref, z, z)
    orig = simulate_observed_walk(LIPM, gains, L, example.zmp_ref, z, z)
    return ExampleRun(example, log, same, orig)


def error_frames(example: Example) -> np.ndarray:
    return np.flatnonzero((example.com_err != 0) | (example.zmp_err != 0))


def summary(run: ExampleRun) -> dict[str, float]:
    """Numbers of one run [m]: deviations of the observed ZMP after the first error's T + 2."""
    T = int(error_frames(run.example)[0])
    base = run.undisturbed_same_ref if run.example.lunges else run.undisturbed_original
    dev = np.abs(run.log.zmp - base.zmp)
    return {
        "first_error_frame": T,
        "max_zmp_deviation": float(dev.max()),  # vs the undisturbed run on the same reference
        "max_zmp_deviation_after_T2": float(dev[T + 3 :].max()),
        "max_zmp_tracking_error": float(np.abs(run.log.zmp - run.log.zmp_ref)[T:].max()),
        "final_modification": float(run.log.modification[-1]),
    }


def section4_ratio(
    errors: tuple[tuple[float, float, float], ...], lunge_plan: tuple[tuple[float, float], ...] = FIG3_LUNGES
) -> float:
    """The section-4 measure for ``errors`` and lunges ``lunge_plan`` ((time [s], weight), ...).

    Max |ZMP deviation| after the first error's T + 2, with lunges against the undisturbed run on the same
    modified reference, over the same without lunges against the undisturbed run on the original reference.
    """
    without, with_ = (run_example(ex) for ex in fig3_examples(errors, lunge_plan))
    T = int(error_frames(without.example)[0])
    first = np.abs(with_.log.zmp - with_.undisturbed_same_ref.zmp)[T + 3 :].max()
    second = np.abs(without.log.zmp - without.undisturbed_original.zmp)[T + 3 :].max()
    return float(first / second)
