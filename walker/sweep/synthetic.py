"""A cheap, deterministic sweep target for testing and benchmarking the runner itself.

It simulates a unit-mass damped oscillator (natural frequency ``omega``) hit by an impulse, for ``work`` time
steps, and reports the peak displacement; the run "falls" when that peak exceeds ``limit``. A little seeded noise
on the impulse makes seeds matter. ``fail = true`` raises, to exercise the runner's error capture; ``sleep_s``
holds the worker for that long (benchmarks of the runner's overhead use it as a run of known length).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from walker.errors import ConfigError, check_range

_DEFAULTS: dict[str, Any] = {
    "impulse": 1.0,  # [N s]
    "direction": 0.0,  # [deg]
    "omega": 6.0,  # [1/s]
    "damping": 0.2,  # damping ratio
    "limit": 0.1,  # [m]
    "work": 2000,  # integration steps
    "noise": 0.01,  # relative impulse noise
    "sleep_s": 0.0,  # [s]
    "fail": False,
}


class SyntheticTarget:
    def parameter_names(self, scenario: str) -> list[str]:
        return list(_DEFAULTS)

    def validate(self, scenario: str, params: dict[str, Any]) -> None:
        self._resolve(params)

    def _resolve(self, params: dict[str, Any]) -> dict[str, Any]:
        p = {**_DEFAULTS, **params}
        unknown = sorted(set(params) - set(_DEFAULTS))
        if unknown:
            raise ConfigError(f"unknown parameter(s) {unknown}; valid: {', '.join(_DEFAULTS)}")
        check_range("impulse", p["impulse"], 0.0, 1e3, unit="N s")
        check_range("direction", p["direction"], -360.0, 360.0, unit="deg")
        check_range("omega", p["omega"], 0.0, 1e3, lo_open=True, unit="1/s")
        check_range("damping", p["damping"], 0.0, 10.0)
        check_range("limit", p["limit"], 0.0, None, lo_open=True, unit="m")
        check_range("work", p["work"], 1, 10_000_000)
        check_range("sleep_s", p["sleep_s"], 0.0, 3600.0, unit="s")
        return p

    def run(self, scenario: str, params: dict[str, Any], seed: int, log_path: Path | None) -> dict[str, Any]:
        p = self._resolve(params)
        if p["fail"]:
            raise RuntimeError("synthetic failure requested (fail = true)")
        if p["sleep_s"]:
            time.sleep(p["sleep_s"])
        rng = np.random.default_rng(seed)
        dt = 0.001
        a = np.deg2rad(p["direction"])
        v = p["impulse"] * (1.0 + p["noise"] * rng.normal()) * np.array([np.cos(a), np.sin(a)])
        x = np.zeros(2)
        peak = 0.0
        w, z = p["omega"], p["damping"]
        for _ in range(int(p["work"])):
            acc = -w * w * x - 2.0 * z * w * v
            v = v + dt * acc
            x = x + dt * v
            peak = max(peak, float(np.hypot(*x)))
        if log_path is not None:
            from walker.logs import write_log

            write_log(log_path, {"x": [x[0]], "y": [x[1]]}, {"params": params, "seed": seed})
        status = "fell" if peak > p["limit"] else "recovered"
        return {"status": status, "metrics": {"peak_m": peak, "impulse_Ns": float(p["impulse"])}}


TARGET = SyntheticTarget()
