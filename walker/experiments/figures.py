"""Figures of walking logs in the style of the paper's plots (reference ZMP, ZMP, CoM over time, per plane)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

_PLANES = (("x", "sagittal (x)"), ("y", "lateral (y)"))
_COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple")


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _shade_push(ax: Any, log: Any) -> None:
    if "push_fx" not in log:
        return
    t = np.asarray(log["t"])
    active = np.hypot(np.asarray(log["push_fx"]), np.asarray(log["push_fy"])) > 0
    if active.any():
        ax.axvspan(t[active][0], t[active][-1] + 0.01, color="0.6", alpha=0.4, lw=0, label="push")


def plot_walk(log: Any, out: str | Path, title: str = "", truth_label: str = "ZMP (contact forces)") -> Path:
    """Reference ZMP, measured ZMP and estimated CoM per plane (the walk's ``zmp.png``); ``truth_label`` names the
    plant's own ZMP (``zmp_true_x/y``), if the log has it."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    t = np.asarray(log["t"])
    for ax, (p, name) in zip(axes, _PLANES, strict=True):
        ax.plot(t, log[f"zmp_ref_{p}"], color="k", lw=1.2, label="Reference")
        ax.plot(t, log[f"zmp_{p}"], color="tab:red", lw=0.8, label="ZMP (measured)")
        if f"zmp_true_{p}" in log:
            ax.plot(t, log[f"zmp_true_{p}"], color="tab:orange", lw=0.6, alpha=0.7, label=truth_label)
        ax.plot(t, log[f"com_{p}"], color="tab:blue", lw=1.2, label="CoM (estimated)")
        _shade_push(ax, log)
        ax.set_ylabel(f"{name} [m]")
        ax.grid(alpha=0.3)
    return _finish(plt, fig, axes[0], axes[-1], title, out, ncol=3)


def plot_compare(
    logs: Mapping[str, Any],
    out: str | Path,
    *,
    plane: str | None = None,
    title: str = "",
    window: tuple[float, float] | None = None,
) -> Path:
    """ZMP and reference of several runs over each other (the paper's Fig. 4: "ZMP/Reference with/without").

    ``plane`` picks one plane (``"x"`` or ``"y"``); by default both are drawn.
    """
    plt = _pyplot()
    planes = [pp for pp in _PLANES if plane is None or pp[0] == plane]
    fig, axes = plt.subplots(len(planes), 1, figsize=(9, 2.9 * len(planes) + 0.5), sharex=True, squeeze=False)
    for ax, (p, name) in zip(axes[:, 0], planes, strict=True):
        for (label, log), color in zip(logs.items(), _COLORS, strict=False):
            t = np.asarray(log["t"])
            ax.plot(t, log[f"zmp_{p}"], color=color, lw=0.9, label=f"ZMP {label}")
            ax.plot(t, log[f"zmp_ref_{p}"], color=color, lw=1.4, ls="--", label=f"Reference {label}")
        _shade_push(ax, next(iter(logs.values())))
        ax.set_ylabel(f"{name} [m]")
        ax.grid(alpha=0.3)
        if window:
            ax.set_xlim(*window)
    return _finish(plt, fig, axes[0, 0], axes[-1, 0], title, out, ncol=2)


def _finish(plt: Any, fig: Any, top: Any, bottom: Any, title: str, out: str | Path, *, ncol: int) -> Path:
    """Legend, labels and title, then save as PNG (creating the folder) and close."""
    top.legend(loc="upper left", fontsize=8, ncol=ncol)
    bottom.set_xlabel("t [s]")
    if title:
        top.set_title(title)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return out
