"""The ``push`` sweep target: one scenario run per sweep point (see :mod:`walker.sweep.targets`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from walker.experiments.scenario import load_scenario, parameters


class PushTarget:
    """Runs ``scenario`` with the point's dotted-name parameters and the sweep's seed."""

    def parameter_names(self, scenario: str) -> list[str]:
        return [p for p in parameters() if p != "seed"]

    def validate(self, scenario: str, params: dict[str, Any]) -> None:
        load_scenario(scenario).with_params(params)

    def run(self, scenario: str, params: dict[str, Any], seed: int, log_path: Path | None) -> dict[str, Any]:
        from walker.experiments.run import run_scenario

        sc = load_scenario(scenario).with_params({**params, "seed": seed})
        outcome = run_scenario(sc)
        if log_path is not None:
            outcome.write(log_path)
        metrics = {k: float(v) for k, v in outcome.metrics.items() if isinstance(v, int | float)}
        return {"status": outcome.status, "message": outcome.reason, "metrics": metrics}


TARGET = PushTarget()
