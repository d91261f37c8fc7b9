"""``walker lipm fig2|fig3`` write the figure, a Parquet log with provenance and parameters, and the
numbers."""

from __future__ import annotations

import numpy as np

from walker.cli.main import main
from walker.lipm import observer_gain
from walker.lipm.paper_examples import LIPM, OBSERVER
from walker.logs import read_log


def test_fig3_writes_png_and_log_with_metadata(tmp_path, capsys):
    assert main(["lipm", "fig3", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "fig3.png").stat().st_size > 20_000
    df, meta = read_log(tmp_path / "fig3.parquet")
    assert meta["figure"] == "fig3" and "git_commit" in meta["provenance"]
    assert meta["params"]["lipm"] == {"dt": 0.01, "com_height": 0.26, "gravity": 9.81}
    assert meta["params"]["preview"]["horizon"] == 100
    shares = meta["runs"]["with_lunges"]["shares"]
    assert [s["frame"] for s in shares] == [195, 230, 195, 230, 195, 230, 230, 230]
    # the logged reference is the unmodified one plus the shares, each from its frame on
    mod = np.zeros(len(df))
    for s in shares:
        mod[s["frame"] :] += s["m"][0]
    assert np.allclose(df["with_lunges.zmp_ref"] - df["with_lunges.zmp_ref_unmodified"], mod, atol=1e-15)
    nums = meta["numbers"]
    assert nums["with_lunges.max_zmp_deviation_m"] < 0.25 * nums["without_lunges.max_zmp_deviation_m"]
    assert "section4_ratio.com_error_1.7s_80_20" in capsys.readouterr().out


def test_fig2_log_shows_the_first_reaction(tmp_path):
    assert main(["lipm", "fig2", "--out", str(tmp_path)]) == 0
    df, _ = read_log(tmp_path / "fig2.parquet")
    L = observer_gain(LIPM, OBSERVER)
    dev = df["zmp_error.zmp"] - df["zmp_error.undisturbed_original.zmp"]
    assert abs(dev[178] - (L @ [0.0, -0.05])[2]) < 1e-12  # C e(T) one frame after the 1.77 s error
    assert dev[179] > 0.1  # then the controller throws the ZMP the other way (Fig. 2 right)
