"""Sweep reports: survival maps, the largest survived impulse per direction, a Markdown table.

A cell's survival is the fraction of its runs whose status is ``recovered`` (seeds and random samples landing in
the same cell are pooled). The "largest survived" impulse of a direction is reported two ways, because a survival
region need not be contiguous: ``max survived`` (the largest impulse any run survived) and ``all survived up to``
(the largest impulse below which every run survived).

A report works on a partial sweep (stopped, killed, still running): it maps the runs finished so far and says how
many of the sweep's runs that is. The map's colours are cividis (readable with any colour-vision deficiency) and
its axes are labelled with units.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from walker.errors import ConfigError
from walker.sweep.store import read_summary, sweep_total
from walker.sweep.targets import SURVIVED

MAP_COLUMNS = 4  # panels per row of the survival map
MAX_CATEGORIES = 40  # more distinct x values than this are binned

AXIS_LABELS = {  # summary column -> axis label with its unit
    "impulse_Ns": "push impulse [N s]",
    "impulse": "impulse [N s]",
    "push.force": "push force [N]",
    "push.direction": "push direction [deg] (0 forward, 90 left)",
    "direction": "direction [deg]",
    "push.duration": "push duration [s]",
    "push.at": "push start [s]",
    "push.progress": "push phase progress [-]",
    "gait.step_duration": "step duration [s]",
    "gait.speed_x": "forward speed [m/s]",
    "limit": "limit [m]",
    "omega": "omega [1/s]",
    "damping": "damping ratio [-]",
    "seed": "seed [-]",
}


def axis_label(column: str) -> str:
    """The axis label of a summary column, with its unit (``[-]`` for a column of unknown unit)."""
    return AXIS_LABELS.get(column, f"{column} [-]")


@dataclass(frozen=True)
class ReportFiles:
    survival_map: Path
    markdown: Path
    table: Any  # pandas DataFrame of the largest survived impulse per facet and direction
    finished: int = 0  # runs in the summary
    total: int | None = None  # runs of the sweep (sweep.json), None if unknown


def _pick(df: Any, wanted: str | None, candidates: tuple[str, ...], role: str) -> str | None:
    if wanted:
        if wanted not in df.columns:
            raise ConfigError(f"--{role} {wanted!r} is not a column of the summary; columns: {', '.join(df.columns)}")
        return wanted
    for c in candidates:
        if c in df.columns:
            return c
    return None


def largest_survived(df: Any, x: str, y: str, facet: str | None) -> Any:
    import pandas as pd

    rows = []
    groups = df.groupby([facet, y]) if facet else df.groupby([y])
    for key, g in groups:
        facet_value, y_value = key if facet else (None, key[0])
        g = g.sort_values(x)
        ok = g["status"].isin(SURVIVED)
        max_ok = float(g.loc[ok, x].max()) if ok.any() else 0.0
        failed = g.loc[~ok, x]
        first_fail = float(failed.min()) if len(failed) else float("inf")
        below = g.loc[ok & (g[x] < first_fail), x]
        rows.append(
            {
                "facet": facet_value,
                y: y_value,
                "max_survived": max_ok,
                "all_survived_up_to": float(below.max()) if len(below) else 0.0,
                "first_failure": first_fail,
                "runs": len(g),
            }
        )
    return pd.DataFrame(rows)


def variant_labels(df: Any, baseline: str = "none") -> Any:
    """One label per row from the ``balance.*`` and ``walker.*`` columns that vary in the sweep (the ``variant``
    facet): the strategy and ``name=value`` for each varying column that no other one determines and that varies
    among that strategy's rows (a lunge option held fixed for the capture point's rows does not name them);
    ``baseline`` rows (no balance options of their own) get its name and the varying ``walker.*`` columns only."""
    df = df.copy()
    for c in df.columns:  # list-valued parameters (balance.lunge.ratios, walker.observer_Ql): as tuples
        if df[c].dtype == object and df[c].map(lambda v: isinstance(v, list | tuple | np.ndarray)).any():
            df[c] = df[c].map(lambda v: tuple(float(x) for x in v) if isinstance(v, list | tuple | np.ndarray) else v)
    varying = [
        c
        for c in df.columns
        if c.startswith(("balance.", "walker.")) and c != "balance.strategy" and df[c].nunique() > 1
    ]
    lunge_like = df["balance.strategy"] != baseline
    cols = list(varying)
    for c in sorted(cols):  # drop a column that one other column determines (zipped together): shorter labels
        others = [o for o in cols if o != c]
        if any((df[lunge_like].groupby(o)[c].nunique() <= 1).all() for o in others):
            cols.remove(c)  # (a column only a combination of others determines stays: it names a variant)
    base_cols = [c for c in varying if c.startswith("walker.") and df.loc[~lunge_like, c].nunique() > 1]
    strategy = df["balance.strategy"]
    shown_by = {s: [c for c in cols if df.loc[strategy == s, c].nunique() > 1] for s in strategy[lunge_like].unique()}

    def label(row: Any) -> str:
        shown = shown_by[row["balance.strategy"]] if lunge_like[row.name] else base_cols
        extra = [f"{c.split('.', 1)[1]}={row[c]}" for c in shown]
        return " ".join([str(row["balance.strategy"]), *extra])

    return df.apply(label, axis=1)


def make_report(
    sweep_dir: str | Path, *, x: str | None = None, y: str | None = None, facet: str | None = None
) -> ReportFiles:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweep_dir = Path(sweep_dir)
    df = read_summary(sweep_dir)
    x_col = _pick(df, x, ("impulse_Ns", "push.force", "impulse"), "x")
    y_col = _pick(df, y, ("push.direction", "direction"), "y")
    if facet == "variant" and "variant" not in df.columns and "balance.strategy" in df.columns:
        df["variant"] = variant_labels(df)
    facet_col = _pick(df, facet, ("balance.strategy",), "facet")
    if x_col is None or y_col is None:
        raise ConfigError(f"cannot tell which columns to map; pass --x and --y (columns: {', '.join(df.columns)})")
    finished = len(df)
    total = sweep_total(sweep_dir)
    df = df[df["status"] != "error"].copy()
    if df.empty:
        raise ConfigError(f"{sweep_dir}: every run ended in an error; nothing to map")
    xs = np.sort(df[x_col].unique())
    if len(xs) > MAX_CATEGORIES:
        edges = np.linspace(xs[0], xs[-1], 21)
        df["_x"] = np.clip(np.digitize(df[x_col], edges) - 1, 0, 19)
        x_labels = [f"{0.5 * (edges[i] + edges[i + 1]):.2g}" for i in range(20)]
    else:
        df["_x"] = np.searchsorted(xs, df[x_col])
        x_labels = [f"{v:g}" for v in xs]
    ys = np.sort(df[y_col].unique())
    facets = list(dict.fromkeys(df[facet_col])) if facet_col else [None]
    # panels in rows of at most MAP_COLUMNS: a dozen variants in one row would make a figure too wide to read
    ncols = min(len(facets), MAP_COLUMNS)
    nrows = -(-len(facets) // ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.2 * ncols + 1, 3.9 * nrows), squeeze=False, sharey=True, layout="constrained"
    )
    flat = axes.ravel().tolist()
    image: Any = None
    for i, (ax, fv) in enumerate(zip(flat, facets, strict=False)):
        sub = df if fv is None else df[df[facet_col] == fv]
        grid = np.full((len(ys), len(x_labels)), np.nan)
        for (xi, yv), g in sub.groupby(["_x", y_col]):
            grid[int(np.searchsorted(ys, yv)), int(xi)] = float((g["status"].isin(SURVIVED)).mean())
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="cividis", vmin=0, vmax=1)
        ax.set_xticks(range(len(x_labels)), x_labels, rotation=90, fontsize=7)
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys], fontsize=8)
        ax.set_xlabel(axis_label(x_col))
        if i % ncols == 0:
            ax.set_ylabel(axis_label(y_col))
        title = f"{facet_col} = {fv}" if fv is not None else "survival"
        if len(title) > 40:  # a variant's label: wrapped, smaller, so that panels do not overlap
            ax.set_title(textwrap.fill(title, 36), fontsize=7)
        else:
            ax.set_title(title)
    for ax in flat[len(facets) :]:
        ax.set_visible(False)  # the last row's empty places
    fig.colorbar(image, ax=flat, label="fraction of runs recovered [-]", shrink=0.6 if nrows > 1 else 1.0)
    partial = total is not None and finished < total
    if partial:
        fig.suptitle(f"partial sweep: {finished} of {total} runs finished", fontsize=9)
    from walker.outputs import save_figure

    map_path = save_figure(plt, fig, sweep_dir / "survival_map.png")

    table = largest_survived(df, x_col, y_col, facet_col)
    md = [
        f"# Sweep report: {sweep_dir.name}",
        "",
        f"{len(df)} runs (errors excluded); survival = status `recovered`. x = `{x_col}`, y = `{y_col}`"
        + (f", facet = `{facet_col}`." if facet_col else "."),
        "",
        *([f"**Partial sweep**: {finished} of {total} runs have finished.", ""] if partial else []),
        "![survival map](survival_map.png)",
        "",
        f"Largest survived `{x_col}` per `{y_col}` (max survived / all survived up to):",
        "",
    ]
    header = [y_col] + [str(f) for f in facets]
    md.append("| " + " | ".join(header) + " |")
    md.append("|" + "---|" * len(header))
    for yv in ys:
        cells = [f"{yv:g}"]
        for fv in facets:
            r = table[(table[y_col] == yv) & ((table["facet"] == fv) if fv is not None else True)]
            cells.append(f"{r['max_survived'].iloc[0]:.3g} / {r['all_survived_up_to'].iloc[0]:.3g}" if len(r) else "-")
        md.append("| " + " | ".join(cells) + " |")
    if facet_col:
        recovered = df["status"].isin(SURVIVED)
        counts = [f"{int(recovered[df[facet_col] == fv].sum())} of {int((df[facet_col] == fv).sum())}" for fv in facets]
        md.append("| runs survived | " + " | ".join(counts) + " |")
    from walker.outputs import atomic_write

    md_path = atomic_write(sweep_dir / "report.md", "\n".join(md) + "\n")
    return ReportFiles(survival_map=map_path, markdown=md_path, table=table, finished=finished, total=total)
