"""Side-by-side comparison of the balance strategies on the MuJoCo walker.

For every strategy in :data:`walker.balance.registry.STRATEGIES`, on one gait:

* the largest survived impulse per push direction (:func:`walker.experiments.bisect_push.bisect_many`, a 0.01 s
  push whose force is bisected), at one push phase or, with ``phases``, the median over several (survival near
  the limit is not smooth in the phase, so one phase can crown any strategy: docs/baselines.md);
* a *reference push* that every strategy survives (the largest of the shares ``ref_shares`` of the smallest
  lateral limit found for which every strategy recovers: survival is not monotonic in the impulse for every
  strategy): its ZMP error integral after the push and its steps to stabilize (definitions in
  :mod:`walker.experiments.metrics`), the latter with :data:`WALKER_STABILITY`, the metric's default bounds
  on the RMS over a step (2.5 cm ZMP error, 5 cm/s CoM velocity error: the levels of normal walking);
* the control-tick cost in that reference run, median and p99 in microseconds (:class:`TickTimer`), three ways:

  - the strategy's own hook: ``update`` of a step adjuster (lunge, capture point), ``control`` of a pattern
    generator (the MPC);
  - steps 3-5 of the controller tick (:mod:`walker.control.walking_controller`): the balance hook, the plan
    change it makes (reference shift, swing retarget, the feet point-mass terms of the new plan) and the
    reference window with the preview controller, or the pattern generator that replaces all of these. This
    is what a step adjuster needs per tick to do what the MPC's ``control`` does, so it is the like-for-like
    comparison with the MPC; for ``none`` it is the preview controller alone;
  - the whole controller tick (estimation, observer and IK included, which every strategy shares).

Tick costs are wall-clock times on whatever machine runs the comparison (the markdown states it); they are
noisy when other processes share the cores, the medians much less than the p99.
"""

from __future__ import annotations

import math
import platform
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from walker.balance.registry import STRATEGIES
from walker.experiments.metrics import StabilityCriteria, push_metrics
from walker.experiments.scenario import Scenario
from walker.sweep.targets import SURVIVED

WALKER_STABILITY = StabilityCriteria()
"""The metric's default bounds (RMS over a step: ZMP error 2.5 cm, CoM velocity error 5 cm/s), the levels of
normal walking (:mod:`walker.experiments.metrics`)."""


class _Timed:
    """Delegates to ``inner``, timing calls of the method ``method`` into ``sink`` (seconds)."""

    def __init__(self, inner: Any, method: str, sink: list[float]) -> None:
        self._inner, self._method, self._sink = inner, method, sink

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._inner, name)
        if name != self._method:
            return attr

        def timed(*args: Any, **kw: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return attr(*args, **kw)
            finally:
                self._sink.append(time.perf_counter() - t0)

        return timed


class _NoHook:
    """A balance strategy that does nothing: timed like a strategy's, it measures the timer's own cost per call."""

    name = "no-op hook"

    @property
    def events(self) -> list[dict[str, Any]]:
        return []

    def decide(self, view: Any) -> None:
        return None


@dataclass
class TickTimer:
    """``run_scenario(..., instrument=timer)``: times every controller tick, its balance strategy (``decide``, or a
    pattern law's ``control``) and the walker's LIPM half (:meth:`walker.control.lipm_walker.LipmWalker.plan_frame`:
    the strategy, the plan change it makes, the reference window and the preview law, or the pattern law replacing
    them, and the observer's advance).

    ``no_op_hook``: a controller without a strategy gets :class:`_NoHook`, timed the same way, so that ``balance_s``
    holds the timer's own cost per call (the two clock reads and the call through the wrapper, with the caches a
    physics step leaves) rather than any strategy's.
    """

    tick_s: list[float] = field(default_factory=list)
    balance_s: list[float] = field(default_factory=list)  # the strategy: decide, or control
    control_s: list[float] = field(default_factory=list)  # LipmWalker.plan_frame
    no_op_hook: bool = False

    def __call__(self, controller: Any) -> Any:
        lw = controller.lipm_walker
        if self.no_op_hook and lw.strategy is None and lw.law is None:
            lw.strategy = _NoHook()
        if lw.law is not None:
            lw.law = _Timed(lw.law, "control", self.balance_s)
        if lw.strategy is not None:
            lw.strategy = _Timed(lw.strategy, "decide", self.balance_s)
        controller.lipm_walker = _Timed(lw, "plan_frame", self.control_s)
        return _Timed(controller, "step", self.tick_s)

    @staticmethod
    def stats(samples: list[float]) -> tuple[float, float]:
        """(median, p99) [us]; NaN without samples."""
        if not samples:
            return float("nan"), float("nan")
        a = np.asarray(samples) * 1e6
        return float(np.median(a)), float(np.percentile(a, 99))


@dataclass(frozen=True)
class StrategyResult:
    strategy: str
    largest_Ns: dict[str, float]  # [N s] per direction label
    failed_Ns: dict[str, float]  # [N s] smallest failed impulse per direction label
    ref_status: str
    zmp_error_integral: float  # [m s] after the reference push
    steps_to_stabilize: float
    balance_us: tuple[float, float]  # (median, p99) [us] the strategy's own hook
    control_us: tuple[float, float]  # (median, p99) [us] tick steps 3-5: hook, plan change, reference, preview
    tick_us: tuple[float, float]  # (median, p99) [us] the whole controller tick
    distance_m: float  # [m] walked in the reference run
    # [N s] per direction label, the largest survived impulse at each push phase of ``compare(phases=...)`` (in
    # that order; largest_Ns and failed_Ns are then the medians over the phases); empty for one phase
    by_phase: dict[str, tuple[float, ...]] = field(default_factory=dict)


def timed_run(scenario: Scenario, no_op_hook: bool = False) -> tuple[Any, TickTimer]:
    from walker.experiments.run import run_scenario

    timer = TickTimer(no_op_hook=no_op_hook)
    return run_scenario(scenario, instrument=timer), timer


def compare(
    scenario_name: str,
    base: dict[str, Any],
    directions: dict[str, float],
    *,
    strategies: tuple[str, ...] = tuple(STRATEGIES),
    variants: dict[str, dict[str, Any]] | None = None,
    ref_shares: tuple[float, ...] = (0.9, 0.7, 0.5, 0.3),
    workers: int = 2,
    tolerance: float = 0.1,
    hi: float = 2.0,
    phases: tuple[float, ...] = (),
    timing_runs: int = 1,
    progress: bool = False,
    progress_interval: float = 5.0,
    label: str = "baselines",
) -> tuple[list[StrategyResult], float, dict[str, Any]]:
    """Bisect every (strategy, direction), then run the reference push per strategy with tick timing.

    ``base`` holds the dotted overrides shared by every run (gait, phase, push duration); ``directions`` maps a
    label to a push direction [deg]. The reference push is the first of ``ref_shares`` x the smallest
    largest-survived impulse over the strategies in the first direction that every strategy survives (the last
    share if none is). ``variants`` adds rows: label -> overrides (with its ``balance.strategy``), e.g. a lunge with
    other settings. ``phases`` (``push.progress`` values): bisect at each and take the medians; the reference push
    stays at ``base``'s phase. ``timing_runs``: the reference push is run that many times per strategy (the
    strategies interleaved, so a busy spell of the machine hits them alike) and each cost is the median over the
    runs of each run's median (p99). Returns the results, the reference impulse [N s] and the settings used.
    ``progress``: lines on stderr (a bar on a terminal) as bisections and runs finish (``label`` leads them).
    """
    from walker.experiments.bisect_push import bisect_many
    from walker.experiments.scenario import load_scenario
    from walker.sweep.progress import Progress

    rows = {s: {"balance.strategy": s} for s in strategies} | dict(variants or {})
    labels = list(directions)
    at = tuple(phases) or (None,)  # None: base's phase
    jobs = [(name, label, ph) for name in rows for label in labels for ph in at]
    configs = [
        {**base, **rows[name], "push.direction": directions[label], **({} if ph is None else {"push.progress": ph})}
        for name, label, ph in jobs
    ]
    bar = Progress(
        len(configs), label=f"{label} bisections", unit="bisections", interval=progress_interval, enabled=progress
    )
    try:
        found = bisect_many(
            scenario_name,
            configs,
            workers=workers,
            tolerance=tolerance,
            hi=hi,
            on_done=lambda i, res: bar.update("done"),
            on_wait=bar.tick,
        )
    finally:
        bar.close()
    survived: dict[tuple[str, str], list[float]] = {}
    fails: dict[tuple[str, str], list[float]] = {}
    for (name, label, _), res in zip(jobs, found, strict=True):
        survived.setdefault((name, label), []).append(res.largest_survived_Ns)
        fails.setdefault((name, label), []).append(res.smallest_failed_Ns)
    largest = {name: {lab: float(np.median(survived[name, lab])) for lab in labels} for name in rows}
    failed = {name: {lab: float(np.median(fails[name, lab])) for lab in labels} for name in rows}
    by_phase = {name: {lab: tuple(survived[name, lab]) for lab in labels} if phases else {} for name in rows}
    first = labels[0]
    sc0 = load_scenario(scenario_name).with_params(base)
    limit = min(largest[name][first] for name in rows)

    def reference_push(overrides: dict[str, Any], impulse: float) -> Scenario:
        return sc0.with_params(
            {**overrides, "push.direction": directions[first], "push.force": impulse / sc0.push.duration}
        )

    n_runs = len(rows) * timing_runs + timing_runs  # reference runs (first share) and timing rounds with the no-op
    runs_bar = Progress(n_runs, label=f"{label} reference runs", interval=progress_interval, enabled=progress)

    def counted(scenario: Scenario, no_op_hook: bool = False) -> tuple[Any, TickTimer]:
        out = timed_run(scenario, no_op_hook=no_op_hook)
        runs_bar.update(out[0].status)
        return out

    def timer_cost(no_op: Scenario) -> float:
        return TickTimer.stats(counted(no_op, no_op_hook=True)[1].balance_s)[0]

    try:
        for share in ref_shares:
            ref_impulse = share * limit
            runs = {name: counted(reference_push(overrides, ref_impulse)) for name, overrides in rows.items()}
            if all(out.status in SURVIVED for out, _ in runs.values()):
                break
            runs_bar.total += len(rows)  # another share: its runs too
        timers: dict[str, list[TickTimer]] = {name: [timer] for name, (_, timer) in runs.items()}
        # the timer's own cost per hook call: the walker alone with a no-op hook, once per round of timing runs
        no_op = reference_push({"balance.strategy": "none"}, ref_impulse)
        overhead = [timer_cost(no_op)]
        for _ in range(timing_runs - 1):  # the same runs again (deterministic), for their timings only
            for name, overrides in rows.items():
                timers[name].append(counted(reference_push(overrides, ref_impulse))[1])
            overhead.append(timer_cost(no_op))
    finally:
        runs_bar.close()

    def cost(name: str, part: str) -> tuple[float, float]:
        stats = np.array([TickTimer.stats(getattr(t, part)) for t in timers[name]])
        return float(np.median(stats[:, 0])), float(np.median(stats[:, 1]))

    results = []
    for s, (out, _) in runs.items():
        m = out.metrics
        steps = push_metrics(
            out.columns, fell=out.status not in SURVIVED, impulse_Ns=ref_impulse, criteria=WALKER_STABILITY
        )["steps_to_stabilize"]
        results.append(
            StrategyResult(
                s,
                largest[s],
                failed[s],
                out.status,
                float(m.get("zmp_error_integral_after_push", math.nan)),
                float(steps),
                cost(s, "balance_s"),
                cost(s, "control_s"),
                cost(s, "tick_s"),
                float(m.get("distance_m", math.nan)),
                by_phase[s],
            )
        )
    settings = {
        "scenario": scenario_name,
        "base": base,
        "directions": directions,
        "ref_share": share,
        "tolerance_Ns": tolerance,
        "phases": tuple(phases),
        "timing_runs": timing_runs,
        "timer_overhead_us": float(np.median(overhead)),
        "push_duration_s": sc0.push.duration,
        "gait": f"{sc0.gait.speed_x:g} m/s, {sc0.gait.step_duration:g} s steps, "
        f"{sc0.gait.double_support:g} double support share",
    }
    return results, ref_impulse, settings


def _fmt(v: float, spec: str = ".2f") -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def markdown(results: list[StrategyResult], ref_impulse: float, settings: dict[str, Any]) -> str:
    """The comparison as a markdown section (table + settings + the comparison's goals, met or missed)."""
    labels = list(settings["directions"])
    phases = tuple(settings.get("phases", ()))
    at = f" median (at {' / '.join(f'{100 * p:g}' for p in phases)} %)" if phases else ""
    head = (
        ["strategy"]
        + [f"largest survived {lab} [N s]{at}" for lab in labels]
        + [
            f"ref. push {ref_impulse:.2f} N s",
            "ZMP err. integral [mm s]",
            "steps to stabilize",
            "hook med / p99 [us]",
            "hook + plan change + preview (tick steps 3-5) med / p99 [us]",
            "whole tick med / p99 [us]",
            "walked [m]",
        ]
    )
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in results:
        lim = [
            f"{r.largest_Ns[lab]:.2f} ({' / '.join(f'{v:.2f}' for v in r.by_phase[lab])})"
            if r.by_phase
            else f"{r.largest_Ns[lab]:.2f} (fails {_fmt(r.failed_Ns[lab])})"
            for lab in labels
        ]
        bal = "none (no hook)" if math.isnan(r.balance_us[0]) else f"{r.balance_us[0]:.0f} / {r.balance_us[1]:.0f}"
        rows.append(
            "| "
            + " | ".join(
                [
                    r.strategy,
                    *lim,
                    r.ref_status,
                    _fmt(r.zmp_error_integral * 1e3, ".1f"),
                    _fmt(r.steps_to_stabilize, ".0f"),
                    bal,
                    f"{r.control_us[0]:.0f} / {r.control_us[1]:.0f}",
                    f"{r.tick_us[0]:.0f} / {r.tick_us[1]:.0f}",
                    _fmt(r.distance_m),
                ]
            )
            + " |"
        )
    lines = [
        f"Gait: {settings['gait']}; scenario `{settings['scenario']}` with "
        + ", ".join(f"`{k} = {v}`" for k, v in settings["base"].items())
        + f"; push {settings['push_duration_s']:g} s long, directions "
        + ", ".join(f"{k} = {v:g} deg" for k, v in settings["directions"].items())
        + f"; bisection tolerance {settings['tolerance_Ns']:g} N s"
        + (
            f"; largest survived impulse: the median over pushes {', '.join(f'{100 * p:g}' for p in phases)} % "
            "into the single support (each phase's in brackets), which the goals below are judged on"
            if phases
            else ""
        )
        + ". Reference push: "
        f"{settings['ref_share']:g} x the smallest lateral limit = {ref_impulse:.2f} N s in the "
        f"{labels[0]} direction; steps to stabilize with ZMP error <= "
        f"RMS {WALKER_STABILITY.zmp_error * 100:g} cm and RMS CoM velocity error <= "
        f"{WALKER_STABILITY.com_velocity_error * 100:g} cm/s over a whole step. Machine: "
        f"{platform.processor() or platform.machine()}, "
        "2 cores shared with other jobs (timings are wall clock"
        + (
            f"; each the median over {settings['timing_runs']} runs of the reference push, the strategies interleaved)."
            if settings.get("timing_runs", 1) > 1
            else ")."
        ),
        "",
        *rows,
        "",
    ]
    overhead = settings.get("timer_overhead_us")
    if overhead is not None:
        lines += [
            f"Timer's own cost: {overhead:.1f} us per hook call (median; a hook that returns at once, timed the same "
            "way on the walker alone's reference push, once per round of timing runs). The table gives the hook "
            "costs as timed; the cost goals below are judged net of it (the strategy's own code), with the ratio "
            "as timed beside.",
            "",
        ]
    lines += goals(results, labels, timer_overhead_us=overhead or 0.0)
    return "\n".join(lines) + "\n"


def _times(mpc: float, lunge: float) -> str:
    """How the lunge's cost compares with the MPC's, as a factor that reads the right way round."""
    if lunge <= mpc:
        return f"lunge {mpc / lunge:.1f}x cheaper"
    return f"lunge {lunge / mpc:.1f}x dearer"


def goals(results: list[StrategyResult], labels: list[str], *, timer_overhead_us: float = 0.0) -> list[str]:
    """The comparison's two goals, each stated as met or missed with the numbers, for the lunge and each lunge variant
    (a row whose label starts with ``lunge``).

    The cost goal compares the hooks' medians net of ``timer_overhead_us`` (the timer's own cost per call, which
    is a fifth of a quiet lunge tick as timed and about a five-hundredth of the MPC's), the ratio as timed beside
    it; with 0 (no calibration) the two are the same and the line gives one. A hook no dearer than the timer
    itself cannot be resolved net of it: it is judged as timed.
    """
    by = {r.strategy: r for r in results}
    out = []
    lunges = [r.strategy for r in results if r.strategy.startswith("lunge")]
    for name in lunges:
        for lab in labels:
            best = max(r.largest_Ns[lab] for r in results)
            winner = max(results, key=lambda r: r.largest_Ns[lab]).strategy
            mine = by[name].largest_Ns[lab]
            ok = mine >= 0.9 * best
            out.append(
                f"- Goal, {name} within 10 % of the best survived impulse ({lab}): "
                f"{'met' if ok else 'missed'}: {name} {mine:.2f} N s, best {best:.2f} N s ({winner})."
            )
    if "mpc" not in by:
        return out
    mpc = by["mpc"]
    (mb, mb99), (mc, mc99), mt = mpc.balance_us, mpc.control_us, mpc.tick_us[0]
    for name in lunges:
        lunge = by[name]
        (lb, lb99), (lc, lc99), lt = lunge.balance_us, lunge.control_us, lunge.tick_us[0]
        o = timer_overhead_us if lb > timer_overhead_us else 0.0
        net_l, net_m = lb - o, mb - o
        ratio = net_m / net_l
        timed = f"; as timed {mb / lb:.1f}x, {lb:.1f} vs {mb:.0f} us" if o else ""
        out.append(
            f"- Goal, {name} tick cost >= 100x below the MPC's, on the strategy's own hook (the lunge's `update` vs "
            f"the MPC's `control`): {'met' if ratio >= 100 else 'missed'}: {ratio:.1f}x median "
            + (
                f"net of the timer's {o:.1f} us ({net_l:.1f} vs {net_m:.0f} us{timed})"
                if o
                else f"({lb:.1f} vs {mb:.0f} us)"
            )
            + f", {mb99 / lb99:.1f}x p99 ({lb99:.0f} vs {mb99:.0f} us as timed; the lunge's p99 is a tick that moves "
            "footsteps)."
        )
        if name != "lunge":
            continue
        out.append(
            "- Like for like (the MPC's `control` replaces the preview controller, so the lunge's counterpart is "
            "tick steps 3-5: hook, plan change, reference window and preview controller): lunge "
            f"{lc:.0f} vs MPC {mc:.0f} us median ({_times(mc, lc)}), {lc99:.0f} vs {mc99:.0f} us p99 "
            f"({_times(mc99, lc99)}; a tick that moves footsteps refills the feet point-mass terms over the preview "
            f"window). Whole controller tick: {lt:.0f} vs {mt:.0f} us median ({_times(mt, lt)}); the shared "
            "estimation, observer and IK dominate it, so no strategy can make the whole tick 100x cheaper."
        )
    return out
