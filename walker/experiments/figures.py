"""Figures of walking logs in the style of the paper's plots (reference ZMP, ZMP, CoM over time, per plane).

Every figure says how each run ended (its status and end time in the legend, and a mark where a run stopped
early), shades the push as a band wide enough to see, keeps its legend outside the axes (it never covers data),
labels its axes with units, and draws with the Okabe-Ito colours (distinguishable with every common colour-vision
deficiency) plus line styles, so that no two curves differ by hue alone.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from walker.outputs import save_figure

# Okabe & Ito (2008), "Color Universal Design": safe for protanopia, deuteranopia and tritanopia
OKABE_ITO = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "bluish_green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish_purple": "#CC79A7",
}
RUN_COLORS = (OKABE_ITO["blue"], OKABE_ITO["vermillion"], OKABE_ITO["bluish_green"], OKABE_ITO["reddish_purple"])
PUSH_COLOR = OKABE_ITO["yellow"]
PUSH_MIN_WIDTH = 0.012  # [-] share of the time axis the push band covers at least (a 0.01 s push is a hairline)
_PLANES = (("x", "sagittal x [m]"), ("y", "lateral y [m]"))
TIME_LABEL = "time t [s]"


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def display_status(status: str, pushed: bool) -> str:
    """The outcome in words: a walk that was never pushed and walked to its end ``completed`` (it had nothing to
    recover from); otherwise the status (``recovered``, ``fell``, ``diverged``)."""
    return "completed" if status == "recovered" and not pushed else status


def push_interval(log: Any) -> tuple[float, float] | None:
    """[s] start and end of the push in a log (``push_fx/y`` non-zero), None without one."""
    if "push_fx" not in log or "push_fy" not in log:
        return None
    t = np.asarray(log["t"])
    active = np.hypot(np.asarray(log["push_fx"]), np.asarray(log["push_fy"])) > 0
    if not active.any():
        return None
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return float(t[active][0]), float(t[active][-1]) + dt


def ran_to_end(status: str) -> bool:
    return status in ("recovered", "completed")


def end_text(status: str, t_end: float, pushed: bool) -> str:
    """``fell at 2.17 s`` for a run that stopped early, ``recovered, ran to 10.00 s`` for one that ran to its end."""
    shown = display_status(status, pushed)
    return f"{shown}, ran to {t_end:.2f} s" if ran_to_end(status) else f"{shown} at {t_end:.2f} s"


def _shade_push(ax: Any, interval: tuple[float, float] | None, span: tuple[float, float], label: str) -> Any:
    """The push as a band at least PUSH_MIN_WIDTH of the time axis wide, starting where the push starts."""
    if interval is None:
        return None
    t0, t1 = interval
    width = max(t1 - t0, PUSH_MIN_WIDTH * (span[1] - span[0]))
    return ax.axvspan(t0, t0 + width, color=PUSH_COLOR, alpha=0.55, lw=0.8, ec=OKABE_ITO["orange"], label=label)


def _push_label(interval: tuple[float, float]) -> str:
    return f"push {interval[0]:.2f}-{interval[1]:.2f} s"


def plot_walk(log: Any, out: str | Path, title: str = "", truth_label: str = "ZMP (contact forces)") -> Path:
    """Reference ZMP, measured ZMP and estimated CoM per plane (the walk's ``zmp.png``); ``truth_label`` names the
    plant's own ZMP (``zmp_true_x/y``), if the log has it."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.2), sharex=True, layout="constrained")
    t = np.asarray(log["t"])
    span = (float(t[0]), float(t[-1])) if len(t) else (0.0, 1.0)
    push = push_interval(log)
    for ax, (p, name) in zip(axes, _PLANES, strict=True):
        ax.plot(t, log[f"zmp_ref_{p}"], color=OKABE_ITO["black"], lw=1.3, label="Reference ZMP")
        ax.plot(t, log[f"zmp_{p}"], color=OKABE_ITO["blue"], lw=0.8, label="ZMP (measured)")
        if f"zmp_true_{p}" in log:
            ax.plot(
                t, log[f"zmp_true_{p}"], color=OKABE_ITO["vermillion"], lw=0.7, ls="--", alpha=0.85, label=truth_label
            )
        ax.plot(t, log[f"com_{p}"], color=OKABE_ITO["bluish_green"], lw=1.4, ls="-.", label="CoM (estimated)")
        _shade_push(ax, push, span, _push_label(push) if push else "")
        ax.set_ylabel(f"ZMP, CoM {name}")
        ax.grid(alpha=0.3)
    return _finish(plt, fig, axes[0], axes[-1], title, out)


def plot_compare(
    logs: Mapping[str, Any],
    out: str | Path,
    *,
    plane: str | None = None,
    title: str = "",
    window: tuple[float, float] | None = None,
    outcomes: Mapping[str, tuple[str, float]] | None = None,
) -> Path:
    """ZMP and reference of several runs over each other (the paper's Fig. 4: "ZMP/Reference with/without").

    ``plane`` picks one plane (``"x"`` or ``"y"``); by default both are drawn. ``outcomes`` gives each run's
    (status, end time [s]): the legend says how it ended, and a run that fell or diverged is marked where it
    stopped (a cross on its last ZMP and a dotted line).
    """
    plt = _pyplot()
    planes = [pp for pp in _PLANES if plane is None or pp[0] == plane]
    fig, axes = plt.subplots(
        len(planes), 1, figsize=(9, 2.9 * len(planes) + 1.4), sharex=True, squeeze=False, layout="constrained"
    )
    ends = {label: float(np.asarray(log["t"])[-1]) for label, log in logs.items()}
    starts = [float(np.asarray(log["t"])[0]) for log in logs.values()]
    span = (min(starts), max(ends.values())) if starts else (0.0, 1.0)
    for ax, (p, name) in zip(axes[:, 0], planes, strict=True):
        pushes = {}
        for (label, log), color in zip(logs.items(), RUN_COLORS, strict=False):
            t = np.asarray(log["t"])
            interval = push_interval(log)
            if interval is not None:
                pushes[interval] = True
            status, t_end = (outcomes or {}).get(label, ("", ends[label]))
            how = f" ({end_text(status, t_end, interval is not None)})" if status else ""
            zmp = np.asarray(log[f"zmp_{p}"], dtype=float)
            ax.plot(t, zmp, color=color, lw=0.9, label=f"ZMP {label}{how}")
            ax.plot(t, log[f"zmp_ref_{p}"], color=color, lw=1.4, ls="--", label=f"Reference {label}")
            finite = np.flatnonzero(np.isfinite(zmp))
            if status and not ran_to_end(status) and len(finite):
                k = finite[-1]
                ax.plot(t[k], zmp[k], marker="X", ms=10, color=color, mec="white", ls="", zorder=5)
                ax.axvline(t_end, color=color, lw=1.0, ls=":")
        first = next(iter(pushes), None)
        _shade_push(ax, first, span, _push_label(first) if first else "")
        ax.set_ylabel(f"ZMP {name}")
        ax.grid(alpha=0.3)
        if window:
            ax.set_xlim(*window)
    return _finish(plt, fig, axes[0, 0], axes[-1, 0], title, out)


def _finish(plt: Any, fig: Any, top: Any, bottom: Any, title: str, out: str | Path) -> Path:
    """Legend below the axes (outside them: it covers no data), labels and title, then save and close."""
    handles, labels = top.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    bottom.set_xlabel(TIME_LABEL)
    if title:
        top.set_title(title, fontsize=10)
    return save_figure(plt, fig, out)
