"""``walker lipm fig2|fig3 --out DIR``: the paper's model-only Figures 2 and 3 as PNG plus a Parquet log
each."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

FIGURES = ("fig2", "fig3")


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("lipm", help="the paper's 3D-LIPM examples (Figures 2 and 3)")
    sub = parser.add_subparsers(dest="figure", required=True, metavar="FIGURE")
    for name, text in (
        ("fig2", "a CoM and a ZMP error balanced by the controller alone (paper Fig. 2)"),
        ("fig3", "five measured errors without and with lunges at 1.95 s and 2.3 s (paper Fig. 3)"),
    ):
        p = sub.add_parser(name, help=text, description=text)
        p.add_argument("--out", default="results/paper", help="output directory")
        p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from walker.lipm import paper_examples as px

    if args.figure == "fig2":
        runs = [px.run_example(ex) for ex in px.fig2_examples()]
        titles = ["CoM error (0.005 m, 0) at 1.77 s", "ZMP error (0, -0.05 m) at 1.77 s"]
        layout = (1, 2)
    else:
        runs = [px.run_example(ex) for ex in px.fig3_examples()]
        titles = ["balanced by the controller only", "with lunges at 1.95 s (80 %) and 2.3 s (20 %)"]
        layout = (2, 1)
    from walker.outputs import prepare_out_dir

    out = prepare_out_dir(args.out)
    png = out / f"{args.figure}.png"
    _plot(runs, titles, layout, png)
    numbers = _numbers(args.figure, runs)
    log = _write_log(out / f"{args.figure}.parquet", args.figure, runs, numbers)
    print(f"wrote {png} and {log}")
    for key, value in numbers.items():
        print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}")
    return 0


def _numbers(figure: str, runs: list) -> dict[str, Any]:
    from walker.lipm import paper_examples as px

    nums: dict[str, Any] = {}
    for r in runs:
        T = int(px.error_frames(r.example)[0])
        s = px.summary(r)
        dev = r.log.zmp - (r.undisturbed_same_ref.zmp if r.example.lunges else r.undisturbed_original.zmp)
        name = r.example.name
        nums[f"{name}.zmp_deviation_T+1_m"] = float(dev[T + 1])
        nums[f"{name}.zmp_deviation_T+2_m"] = float(dev[T + 2])
        nums[f"{name}.max_zmp_deviation_m"] = s["max_zmp_deviation"]
        nums[f"{name}.max_zmp_deviation_after_T+2_m"] = s["max_zmp_deviation_after_T2"]
        nums[f"{name}.max_zmp_tracking_error_m"] = s["max_zmp_tracking_error"]
        if r.example.lunges:
            for i, m in enumerate(r.log.lunge_offsets[:, 0]):
                nums[f"{name}.lunge{i}_frame{r.example.lunges[i].frame}_shift_m"] = float(m)
            nums[f"{name}.fallbacks"] = len(r.log.fallbacks)
    if figure == "fig3":
        first = px.FIG3_ERRORS[:1]  # the 5 mm CoM error at 1.7 s alone
        nums["section4_ratio.com_error_1.7s_one_lunge_1.95s"] = px.section4_ratio(first, ((1.95, 1.0),))
        nums["section4_ratio.com_error_1.7s_80_20"] = px.section4_ratio(first)
        nums["max_zmp_deviation_ratio.with_over_without"] = (
            nums["with_lunges.max_zmp_deviation_m"] / nums["without_lunges.max_zmp_deviation_m"]
        )
    return nums


def _plot(runs: list, titles: list[str], layout: tuple[int, int], path: Path) -> None:
    import matplotlib.pyplot as plt

    from walker.experiments.figures import OKABE_ITO as C
    from walker.lipm import paper_examples as px
    from walker.outputs import save_figure

    rows, cols = layout
    fig, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 3.4 * rows), sharey=True, squeeze=False)
    for ax, r, title in zip(axes.ravel(), runs, titles, strict=True):
        t = r.log.time
        sel = (t >= 1.3) & (t <= 3.0)
        ax.plot(t[sel], r.log.zmp_ref[sel], color=C["black"], lw=1.6, label="Reference")
        ax.plot(t[sel], r.log.com[sel], color=C["blue"], lw=1.4, label="CoM")
        ax.plot(t[sel], r.log.zmp[sel], color=C["vermillion"], lw=1.0, ls="--", label="ZMP")
        if r.example.lunges:
            ax.plot(t[sel], r.example.zmp_ref[sel], color="0.6", lw=1.0, ls=":", label="Reference (unmodified)")
        for k in px.error_frames(r.example):
            ax.axvline(t[k], color=C["orange"], lw=0.9, ls="--")
        for lunge in r.example.lunges:
            ax.axvline(t[lunge.frame], color=C["bluish_green"], lw=0.9, ls="-.")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("lateral position y [m]")
    handles, labels = axes.ravel()[-1].get_legend_handles_labels()
    handles.append(plt.Line2D([], [], color=C["orange"], ls="--", lw=0.9))
    labels.append("measured error")
    if any(r.example.lunges for r in runs):
        handles.append(plt.Line2D([], [], color=C["bluish_green"], ls="-.", lw=0.9))
        labels.append("lunge")
    fig.legend(handles, labels, loc="lower center", ncol=len(labels) if cols > 1 else 3, frameon=False, fontsize=9)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    save_figure(plt, fig, path)


def _write_log(path: Path, figure: str, runs: list, numbers: dict[str, Any]) -> Path:
    from walker.lipm import paper_examples as px
    from walker.logs import write_log
    from walker.provenance import provenance

    cols: dict[str, Any] = {"time": runs[0].log.time}
    meta_runs = {}
    for r in runs:
        n = r.example.name
        cols.update(
            {
                f"{n}.zmp_ref": r.log.zmp_ref,
                f"{n}.com": r.log.com,
                f"{n}.com_vel": r.log.com_vel,
                f"{n}.zmp": r.log.zmp,
                f"{n}.u": r.log.u,
                f"{n}.modification": r.log.modification,
                f"{n}.com_err": r.example.com_err,
                f"{n}.zmp_err": r.example.zmp_err,
                f"{n}.zmp_ref_unmodified": r.example.zmp_ref,
                f"{n}.undisturbed_same_ref.zmp": r.undisturbed_same_ref.zmp,
                f"{n}.undisturbed_original.zmp": r.undisturbed_original.zmp,
            }
        )
        meta_runs[n] = {
            "lunges": [dataclasses.asdict(lg) for lg in r.example.lunges],
            "shares": [{**s._asdict(), "m": s.m.tolist()} for s in r.log.shares],
        }
    meta = {
        "figure": figure,
        "provenance": provenance(),
        "params": {
            "lipm": dataclasses.asdict(px.LIPM),
            "preview": dataclasses.asdict(px.PREVIEW),
            "observer": px.OBSERVER.as_dict(),
            "zmp_shape": [list(p) for p in px.SHAPE.points],
            "plan": [dataclasses.asdict(s) for s in px.walk_plan()],
            "errors": px.FIG2_ERRORS if figure == "fig2" else px.FIG3_ERRORS,
            "lunges": px.FIG3_LUNGES if figure == "fig3" else (),
        },
        "runs": meta_runs,
        "numbers": numbers,
    }
    return write_log(path, cols, meta)
