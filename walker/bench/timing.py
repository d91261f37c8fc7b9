"""Per-call timing with percentiles."""

from __future__ import annotations

import gc
import time
from collections.abc import Callable

import numpy as np


def time_calls(fn: Callable[[int], object], n: int, warmup: int = 200) -> np.ndarray:
    """Wall time [us] of ``fn(i)`` for i = 0 .. n - 1, each call timed on its own (GC off while timing)."""
    for i in range(warmup):
        fn(i)
    out = np.empty(n)
    clock = time.perf_counter_ns
    enabled = gc.isenabled()
    gc.disable()
    try:
        for i in range(n):
            t0 = clock()
            fn(i)
            out[i] = clock() - t0
    finally:
        if enabled:
            gc.enable()
    return out / 1e3


def stats(us: np.ndarray) -> tuple[float, float]:
    """(median, p99) in microseconds."""
    return float(np.median(us)), float(np.percentile(us, 99))
