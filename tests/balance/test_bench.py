"""The tick-cost bench measures what it claims: real adjustments, real MPC solves."""

from __future__ import annotations

import numpy as np

from walker.balance import bench
from walker.balance.capture_point import CapturePointAdjuster


class _Counting(CapturePointAdjuster):
    def __init__(self):
        super().__init__()
        self.applied = 0

    def adjust(self, est, plan, nominal):
        adj = super().adjust(est, plan, nominal)
        self.applied += adj is not None
        return adj


def test_bench_times_a_capture_point_that_really_adjusts_and_an_mpc_that_solves(capsys):
    counting = _Counting()
    times = bench.time_adjuster(counting, n_ticks=220)
    assert times.shape == (220,) and np.all(times > 0) and counting.applied >= 1
    total, solver = bench.time_mpc(n_ticks=30)
    assert np.all(solver > 0) and np.all(total > solver)
    assert bench.main(["--ticks", "200"]) == 0
    rows = capsys.readouterr().out.strip().splitlines()
    assert [r.split("|")[1].strip() for r in rows[2:]] == [
        "none",
        "capture_point",
        "mpc (step, 2 QPs)",
        "mpc (DAQP solver only)",
    ]
