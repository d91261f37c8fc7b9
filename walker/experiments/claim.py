"""The paper's section-4 claim over a push sweep: where the lunge needs fewer steps and has the smaller ZMP error.

``walker claim SWEEP_DIR`` reads a push sweep (``walker sweep``) with ``balance.strategy`` ``none`` and one or more
lunge variants and writes ``SWEEP_DIR/claim.md``, ``claim.png`` and ``claim.csv``. A *push* is one combination of
``gait.step_duration``, ``push.progress`` (how far into the single support the push comes), ``push.direction``
and the impulse (each a column of the sweep: set the fixed ones in its ``[fixed]`` table); a *variant* one
combination of the ``balance.*`` settings that vary among the lunge's rows; a *facet* one combination of the
``walker.*`` settings that vary (the observer weights, say: none and a variant are compared within a facet).

Each push of a facet falls, per variant, in one class:

* **claim**: both survive with every seed, and the variant's median steps to stabilize are fewer *and* its median
  ZMP error integral after the push is smaller than none's (paper section 4; medians over the seeds; definitions
  in :mod:`walker.experiments.metrics`); *next step* if its median steps are 1;
* **no better**: both survive, not the claim (*no worse*: steps not more and the integral at most 5 % more);
* **lunge only**: the variant survives with every seed, none does not; **none only**: the reverse;
* **both fall**: neither survives with every seed.

The *time to landing* of a push is how long before the swing foot's planned landing it comes:
(1 - progress) x the single support's duration ((1 - double_support) x step duration). The region is stated over
it: per time-to-landing bin, the share of the pushes both survive where the claim holds.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np

from walker.errors import ConfigError
from walker.sweep.report import variant_labels
from walker.sweep.store import read_summary
from walker.sweep.targets import SURVIVED

BASELINE = "none"
KEYS = ("gait.step_duration", "push.progress", "push.direction", "impulse_Ns")
CLASSES = ("claim", "lunge only", "no better", "none only", "both fall")
BINS = (0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0)  # [s] time to landing
NO_WORSE_INTEGRAL = 1.05  # [-] "no worse": the integral at most this times none's
DOUBLE_SUPPORT = 0.2  # the scenarios' gait.double_support when the sweep does not set it


def _text(value: Any) -> str:
    return str([float(v) for v in value]) if isinstance(value, list | tuple | np.ndarray) else str(value)


def _labels(df: Any) -> tuple[Any, Any]:
    """(facet, variant) labels per row (module docstring)."""
    walker_cols = [c for c in df.columns if c.startswith("walker.") and df[c].map(_text).nunique() > 1]
    if walker_cols:
        facet = df.apply(lambda r: ", ".join(f"{c[7:]} = {_text(r[c])}" for c in walker_cols), axis=1)
    else:
        facet = np.full(len(df), "")
    variant = variant_labels(df.drop(columns=walker_cols), BASELINE)
    return facet, variant


def _outcome(g: Any) -> tuple[bool, float, float]:
    """(every seed survived, median steps, median integral over the seeds that survived)."""
    ok = g[g["status"].isin(SURVIVED)]
    steps = float(np.median(ok["steps_to_stabilize"].fillna(np.inf))) if len(ok) else np.nan
    integral = float(np.median(ok["zmp_error_integral_after_push"])) if len(ok) else np.nan
    return len(ok) == len(g), steps, integral


def classify(df: Any) -> Any:
    """One row per facet, push and variant: the class, time to landing, both sides' steps and integrals."""
    import pandas as pd

    missing = [c for c in (*KEYS, "balance.strategy", "status") if c not in df.columns]
    if missing:
        raise ConfigError(
            f"claim: the sweep has no column(s) {', '.join(missing)}; a push sweep that sets gait.step_duration, "
            "push.progress, push.direction and the push (in [fixed] or [grid]) and balance.strategy is needed"
        )
    df = df[df["status"] != "error"].copy()
    df["facet"], df["variant"] = _labels(df)
    if BASELINE not in set(df["variant"]) or df["variant"].nunique() < 2:
        raise ConfigError(
            f"claim: needs the variant {BASELINE!r} and at least one other, got {sorted(set(df['variant']))}"
        )
    ds = df["gait.double_support"] if "gait.double_support" in df.columns else DOUBLE_SUPPORT
    df["time_to_landing_s"] = (1.0 - df["push.progress"]) * (1.0 - ds) * df["gait.step_duration"]
    rows = []
    for key, g in df.groupby(["facet", *KEYS], sort=True):
        base = g[g["variant"] == BASELINE]
        if not len(base):
            continue
        b_ok, b_steps, b_int = _outcome(base)
        for variant, gv in g[g["variant"] != BASELINE].groupby("variant", sort=True):
            v_ok, v_steps, v_int = _outcome(gv)
            if b_ok and v_ok:
                cls = "claim" if v_steps < b_steps and v_int < b_int else "no better"
            else:
                cls = "lunge only" if v_ok else "none only" if b_ok else "both fall"
            rows.append(
                {
                    "facet": key[0],
                    "variant": variant,
                    **dict(zip(KEYS, key[1:], strict=True)),
                    "time_to_landing_s": float(g["time_to_landing_s"].iloc[0]),
                    "class": cls,
                    "next_step": cls == "claim" and v_steps == 1,
                    "no_worse": bool(b_ok and v_ok and v_steps <= b_steps and v_int <= NO_WORSE_INTEGRAL * b_int),
                    "seeds": len(gv),
                    "steps_none": b_steps,
                    "steps_variant": v_steps,
                    "integral_none": b_int,
                    "integral_variant": v_int,
                }
            )
    if not rows:
        raise ConfigError("claim: no push was run with both none and a lunge variant")
    return pd.DataFrame(rows)


def counts(cells: Any) -> dict[str, int]:
    """The claim counts of one facet and variant."""
    c = cells["class"].value_counts()
    return {
        "both survive": int(c.get("claim", 0) + c.get("no better", 0)),
        "claim": int(c.get("claim", 0)),
        "claim, next step": int(cells["next_step"].sum()),
        "no worse": int(cells["no_worse"].sum()),
        "lunge only": int(c.get("lunge only", 0)),
        "none only": int(c.get("none only", 0)),
        "both fall": int(c.get("both fall", 0)),
    }


def bins(cells: Any) -> list[tuple[str, dict[str, int]]]:
    """Per time-to-landing bin: its label and :func:`counts`."""
    out = []
    for lo, hi in itertools.pairwise(BINS):
        sub = cells[(cells["time_to_landing_s"] > lo - 1e-9) & (cells["time_to_landing_s"] < hi - 1e-9)]
        if len(sub):
            out.append((f"{lo:g}-{hi:g}", counts(sub)))
    return out


def region_statement(cells: Any) -> str:
    """The region in words: the counts and the time-to-landing bins where the claim holds for at least half the
    pushes both survive."""
    total = counts(cells)
    held = [label for label, c in bins(cells) if c["both survive"] and c["claim"] >= 0.5 * c["both survive"]]
    text = f"The claim holds for {total['claim']} of the {total['both survive']} pushes both survive"
    if held:
        text += "; for at least half of them at times to landing of " + ", ".join(f"{b} s" for b in held)
    else:
        text += "; in no time-to-landing bin for half of them"
    return text + f". Only the lunge survives {total['lunge only']} pushes, only none {total['none only']}."


def _push_cell(row: Any, side: str) -> str:
    steps, integral = row[f"steps_{side}"], row[f"integral_{side}"]
    if not np.isfinite(integral):
        return "fell"
    return f"{'-' if not np.isfinite(steps) else f'{steps:g}'} / {1000 * integral:.1f}"


def write_report(sweep_dir: str | Path) -> Path:
    """claim.md, claim.csv and claim.png of the sweep in ``sweep_dir`` (module docstring)."""
    from walker.outputs import atomic_write

    sweep_dir = Path(sweep_dir)
    cells = classify(read_summary(sweep_dir))
    lines = [
        f"# Lunge vs none: {sweep_dir.name}",
        "",
        f"Made by `walker claim {sweep_dir}`. Classes and counts: `walker/experiments/claim.py`. Time to landing:"
        " how long before the swing foot's planned landing the push comes.",
        "",
        "![classes per push](claim.png)",
    ]
    groups = list(cells.groupby(["facet", "variant"], sort=True))
    lines += ["", "| facet | variant | " + " | ".join(counts(cells)) + " |"]
    lines.append("|---|---|" + "---|" * len(counts(cells)))
    for (facet, variant), fc in groups:
        lines.append(f"| {facet or '-'} | {variant} | " + " | ".join(str(v) for v in counts(fc).values()) + " |")
    for (facet, variant), fc in groups:
        lines += ["", f"## {variant}" + (f", {facet}" if facet else ""), "", region_statement(fc), ""]
        names = list(counts(fc))
        lines += ["| time to landing [s] | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
        for label, c in bins(fc):
            lines.append(f"| {label} | " + " | ".join(str(v) for v in c.values()) + " |")
        if fc[["gait.step_duration", "push.progress"]].drop_duplicates().shape[0] > 1:
            lines += ["", "| step [s] | phase | to landing [s] | " + " | ".join(CLASSES) + " |"]
            lines.append("|---|---|---|" + "---|" * len(CLASSES))
            for (sd, pr), g in fc.groupby(["gait.step_duration", "push.progress"], sort=True):
                c = g["class"].value_counts()
                lines.append(
                    f"| {sd:g} | {pr:g} | {g['time_to_landing_s'].iloc[0]:.3f} | "
                    + " | ".join(str(int(c.get(k, 0))) for k in CLASSES)
                    + " |"
                )
        if len(fc) <= 120:  # small sweeps: every push, steps / integral [mm s] of none and the variant
            lines += [
                "",
                "| step [s] | phase | direction [deg] | impulse [N s] | none | variant | class |",
                "|---|---|---|---|---|---|---|",
            ]
            for r in fc.sort_values(list(KEYS)).to_dict("records"):
                lines.append(
                    f"| {r['gait.step_duration']:g} | {r['push.progress']:g} | {r['push.direction']:g} | "
                    f"{r['impulse_Ns']:.2f} | {_push_cell(r, 'none')} | {_push_cell(r, 'variant')} | {r['class']} |"
                )
    md = atomic_write(sweep_dir / "claim.md", "\n".join(lines) + "\n")
    atomic_write(sweep_dir / "claim.csv", cells.to_csv(index=False))
    plot_claim(cells, sweep_dir / "claim.png")
    return md


def plot_claim(cells: Any, path: Path) -> None:
    """Per facet and variant (rows) and direction (columns): each push at (time to landing, impulse), coloured by
    its class."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from walker.experiments.figures import OKABE_ITO
    from walker.outputs import save_figure

    groups = list(cells.groupby(["facet", "variant"], sort=True))
    directions = sorted(cells["push.direction"].unique())
    palette = dict(zip(CLASSES, list(OKABE_ITO.values()), strict=False))
    fig, axes = plt.subplots(
        len(groups),
        len(directions),
        figsize=(3.2 * len(directions), 2.8 * len(groups) + 0.6),
        squeeze=False,
        sharex=True,
        sharey=True,
        layout="constrained",
    )
    rng = np.random.default_rng(0)  # a small horizontal jitter: pushes of one time to landing and impulse overlap
    for i, ((facet, variant), fc) in enumerate(groups):
        for j, d in enumerate(directions):
            ax = axes[i][j]
            sub = fc[fc["push.direction"] == d]
            for cls in CLASSES:
                pts = sub[sub["class"] == cls]
                x = pts["time_to_landing_s"] + rng.uniform(-0.006, 0.006, len(pts))
                ax.scatter(x, pts["impulse_Ns"], s=12, color=palette[cls], label=cls)
            title = f"{d:g} deg"
            if j == 0:
                title = f"{variant}" + (f" ({facet})" if facet else "") + f"\n{title}"
            ax.set_title(title, fontsize=8)
            ax.grid(alpha=0.3)
            if i == len(groups) - 1:
                ax.set_xlabel("time to landing [s]")
            if j == 0:
                ax.set_ylabel("impulse [N s]")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(CLASSES), fontsize=8, frameon=False)
    save_figure(plt, fig, path, dpi=120)
