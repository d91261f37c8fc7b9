"""Sweep specifications: which runs a sweep makes, from a TOML file.

```toml
[sweep]
name = "smoke"
target = "push"            # a registered target (see walker.sweep.targets) or "package.module:attribute"
scenario = "paper-push"    # the base scenario the target loads
seeds = [0]                # every point runs once per seed
logs = false               # keep one log per run (off for big sweeps)

[fixed]                    # applied to every run
"sim.duration" = 5.0

[grid]                     # cartesian product of the lists
"push.force" = [200.0, 400.0]
"balance.strategy" = ["none", "lunge"]

[zip]                      # lists of one length, varied together (one run per index)

[random]                   # seeded random samples, combined with every grid point
samples = 8
seed = 1
"push.direction" = { uniform = [0.0, 360.0] }
"balance.strategy" = { choice = ["none", "lunge"] }
```

Each run gets a stable id derived from its parameters and seed, so ``--resume`` recognises finished runs whatever
order they ran in.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from walker.config import read_toml
from walker.errors import ConfigError, check_keys

_SWEEP_KEYS = ("name", "target", "scenario", "seeds", "logs", "description")
_TABLES = ("sweep", "fixed", "grid", "zip", "random")


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep."""

    run_id: str
    index: int  # position in the sweep's expansion order
    params: dict[str, Any]  # dotted parameter name -> value (fixed, grid, zip and random merged)
    seed: int


@dataclass(frozen=True)
class SweepSpec:
    name: str
    target: str
    scenario: str
    seeds: tuple[int, ...]
    logs: bool
    fixed: dict[str, Any]
    grid: dict[str, list[Any]]
    zipped: dict[str, list[Any]]
    random: dict[str, Any]
    description: str = ""

    @property
    def varied(self) -> list[str]:
        """Names of the parameters that change between runs."""
        names = list(self.grid) + list(self.zipped) + [k for k in self.random if k not in ("samples", "seed")]
        return names + (["seed"] if len(self.seeds) > 1 else [])

    def parameters(self) -> list[str]:
        return list(self.fixed) + [n for n in self.varied if n != "seed"]

    def runs(self) -> list[RunSpec]:
        """Expand into runs: fixed x grid x zip x random samples x seeds, in a deterministic order."""
        grid_names = list(self.grid)
        grid_points = [
            dict(zip(grid_names, combo, strict=True))
            for combo in itertools.product(*(self.grid[n] for n in grid_names))
        ] or [{}]
        zip_names = list(self.zipped)
        n_zip = len(next(iter(self.zipped.values()))) if self.zipped else 0
        zip_points = [{n: self.zipped[n][i] for n in zip_names} for i in range(n_zip)] or [{}]
        random_points = _sample_random(self.random) or [{}]
        runs: list[RunSpec] = []
        seen: dict[str, int] = {}
        for g, z, r in itertools.product(grid_points, zip_points, random_points):
            for seed in self.seeds:
                params = {**self.fixed, **g, **z, **r}
                run_id = run_identifier(params, seed)
                if run_id in seen:
                    raise ConfigError(
                        f"sweep {self.name!r} expands to the same run twice (params {params}, "
                        f"seed {seed}); remove the duplicate values"
                    )
                seen[run_id] = len(runs)
                runs.append(RunSpec(run_id=run_id, index=len(runs), params=params, seed=int(seed)))
        return runs

    def to_table(self) -> dict[str, Any]:
        """The spec as the TOML tables it came from (stored next to the results)."""
        table: dict[str, Any] = {
            "sweep": {
                "name": self.name,
                "target": self.target,
                "scenario": self.scenario,
                "seeds": list(self.seeds),
                "logs": self.logs,
                "description": self.description,
            }
        }
        for key, value in (("fixed", self.fixed), ("grid", self.grid), ("zip", self.zipped), ("random", self.random)):
            if value:
                table[key] = value
        return table

    def fingerprint(self) -> str:
        return hashlib.sha1(json.dumps(self.to_table(), sort_keys=True, default=str).encode()).hexdigest()[:16]


def run_identifier(params: Mapping[str, Any], seed: int) -> str:
    blob = json.dumps({"params": params, "seed": int(seed)}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:16]


def _sample_random(table: Mapping[str, Any]) -> list[dict[str, Any]]:
    if not table:
        return []
    samples = table.get("samples")
    if not isinstance(samples, int) or isinstance(samples, bool) or not 1 <= samples <= 1_000_000:
        raise ConfigError(f"[random].samples = {samples!r} must be an integer in [1, 1000000]")
    rng = np.random.default_rng(int(table.get("seed", 0)))
    dists = {k: v for k, v in table.items() if k not in ("samples", "seed")}
    points: list[dict[str, Any]] = []
    for _ in range(samples):
        point: dict[str, Any] = {}
        for name, dist in dists.items():  # dict order is file order: deterministic
            point[name] = _draw(name, dist, rng)
        points.append(point)
    return points


def _draw(name: str, dist: Any, rng: np.random.Generator) -> Any:
    if not isinstance(dist, Mapping) or len(dist) != 1:
        raise ConfigError(
            f"[random].{name} must be one of {{uniform = [lo, hi]}}, {{choice = [...]}}, "
            f"{{integers = [lo, hi]}}; got {dist!r}"
        )
    ((kind, arg),) = dist.items()
    if kind == "uniform":
        lo, hi = _pair(name, arg)
        return float(rng.uniform(lo, hi))
    if kind == "integers":
        lo, hi = _pair(name, arg)
        return int(rng.integers(int(lo), int(hi), endpoint=True))
    if kind == "choice":
        if not isinstance(arg, list) or not arg:
            raise ConfigError(f"[random].{name}.choice must be a non-empty list, got {arg!r}")
        return arg[int(rng.integers(len(arg)))]
    raise ConfigError(f"[random].{name}: unknown distribution {kind!r}; valid: uniform, integers, choice")


def _pair(name: str, arg: Any) -> tuple[float, float]:
    if not (isinstance(arg, list) and len(arg) == 2 and all(isinstance(v, int | float) for v in arg)):
        raise ConfigError(f"[random].{name} needs [lo, hi] numbers, got {arg!r}")
    lo, hi = float(arg[0]), float(arg[1])
    if hi < lo:
        raise ConfigError(f"[random].{name}: hi = {hi} is below lo = {lo}")
    return lo, hi


def spec_from_table(table: Mapping[str, Any], *, source: str = "<table>") -> SweepSpec:
    check_keys(f"sweep spec {source}", table.keys(), _TABLES)
    sweep = table.get("sweep")
    if not isinstance(sweep, Mapping):
        raise ConfigError(f"sweep spec {source} needs a [sweep] table with name, target and scenario")
    check_keys(f"[sweep] of {source}", sweep.keys(), _SWEEP_KEYS)
    for key in ("name", "target", "scenario"):
        if not isinstance(sweep.get(key), str) or not sweep[key]:
            raise ConfigError(f"[sweep].{key} must be a non-empty string in {source}, got {sweep.get(key)!r}")
    seeds = sweep.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and s >= 0 for s in seeds):
        raise ConfigError(f"[sweep].seeds must be a non-empty list of integers >= 0, got {seeds!r}")
    if len(set(seeds)) != len(seeds):
        raise ConfigError(f"[sweep].seeds has duplicates: {seeds}")
    grid = dict(table.get("grid", {}))
    for name, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"[grid].{name} must be a non-empty list, got {values!r}")
    zipped = dict(table.get("zip", {}))
    lengths = {n: len(v) if isinstance(v, list) else -1 for n, v in zipped.items()}
    if any(n < 1 for n in lengths.values()) or len(set(lengths.values())) > 1:
        raise ConfigError(f"[zip] needs non-empty lists of one length, got lengths {lengths}")
    fixed = dict(table.get("fixed", {}))
    random = dict(table.get("random", {}))
    names = list(fixed) + list(grid) + list(zipped) + [k for k in random if k not in ("samples", "seed")]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ConfigError(f"parameter(s) set in more than one table: {', '.join(dupes)}")
    if "seed" in names:
        raise ConfigError("vary seeds with [sweep].seeds, not as a parameter named 'seed'")
    spec = SweepSpec(
        name=sweep["name"],
        target=sweep["target"],
        scenario=sweep["scenario"],
        seeds=tuple(int(s) for s in seeds),
        logs=bool(sweep.get("logs", False)),
        fixed=fixed,
        grid=grid,
        zipped=zipped,
        random=random,
        description=str(sweep.get("description", "")),
    )
    if random:
        _sample_random(random)  # validate distributions before anything runs
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    path = Path(path)
    return spec_from_table(read_toml(path, "sweep spec"), source=str(path))
