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

Types are strict (``logs = "false"`` is refused: a boolean is ``true`` or ``false``), seeds are integers in
[0, 2**63) (:data:`walker.errors.SEED_LIMIT`), and a list may not hold one value twice (``[10, 10.0]`` is one push
force twice): each error names the table and field.

Each run gets a stable id, its *identity* (:class:`Identity`): a digest of the target, the base scenario's resolved
parameters, the target's code version, the run's parameters that differ from that base, and its seed. It does not
depend on where in the spec a value came from (fixed, grid, zip or random), on the order of the runs, or on the
spec's name or description, so ``--resume`` recognises every finished run of an extended grid or a longer list of
seeds and runs only the new ones.

Expansion is lazy (:meth:`SweepSpec.iter_runs`): a spec of a million runs is not materialised, and
:meth:`SweepSpec.validation_points` names the few parameter sets worth checking before anything runs (each
distinct value of each axis, each zip row, the extremes of each random distribution), not every run.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from walker.config import read_toml
from walker.errors import ConfigError, check_keys, check_seed, kind_of, show_value

_SWEEP_KEYS = ("name", "target", "scenario", "seeds", "logs", "description")
_TABLES = ("sweep", "fixed", "grid", "zip", "random")
_RANDOM_KEYS = ("samples", "seed")


def normalized(value: Any) -> Any:
    """A parameter value in the form its identity is computed from: an integer is the same number as a float
    (``10`` and ``10.0`` are one push force), a boolean stays a boolean, lists and tables element-wise."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return float(value) if abs(int(value)) < 2**53 else int(value)
    if isinstance(value, float | np.floating):
        return float(value)
    if isinstance(value, list | tuple):
        return [normalized(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): normalized(v) for k, v in value.items()}
    return value


def _key(value: Any) -> str:
    return json.dumps(normalized(value), sort_keys=True, default=str)


def _digest(obj: Any) -> str:
    return hashlib.sha1(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Identity:
    """How a run's identity is computed: ``of(params, seed)`` is a 16-hex-digit digest of the target, the base
    scenario (its resolved parameters: a changed scenario file changes every run), the target's code ``version``,
    the run's parameters that differ from the base, and the seed.

    Parameters equal to the base's are left out, so a ``[fixed]`` entry that only restates the scenario's value, or
    a parameter moved from ``[fixed]`` into ``[grid]``, keeps the identities of the runs it does not change.
    """

    target: str
    scenario: str
    base: Mapping[str, Any] = field(default_factory=dict)  # resolved parameters of the base scenario
    version: str = ""
    _base_key: dict[str, str] = field(init=False, repr=False, compare=False, default_factory=dict)
    _base_digest: str = field(init=False, repr=False, compare=False, default="")

    def __post_init__(self) -> None:
        object.__setattr__(self, "_base_key", {k: _key(v) for k, v in self.base.items()})
        object.__setattr__(self, "_base_digest", _digest({k: normalized(v) for k, v in self.base.items()}))

    def own(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """The parameters of ``params`` that differ from the base, normalized."""
        return {k: normalized(v) for k, v in params.items() if self._base_key.get(k) != _key(v)}

    def of(self, params: Mapping[str, Any], seed: int) -> str:
        blob = {
            "target": self.target,
            "scenario": self.scenario,
            "base": self._base_digest,
            "version": self.version,
            "params": self.own(params),
            "seed": int(seed),
        }
        return _digest(blob)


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
        names = list(self.grid) + list(self.zipped) + [k for k in self.random if k not in _RANDOM_KEYS]
        return names + (["seed"] if len(self.seeds) > 1 else [])

    def parameters(self) -> list[str]:
        return list(self.fixed) + [n for n in self.varied if n != "seed"]

    @functools.cached_property
    def _random_points(self) -> list[dict[str, Any]]:
        return _sample_random(self.random)

    def _zip_points(self) -> list[dict[str, Any]]:
        names = list(self.zipped)
        n = len(next(iter(self.zipped.values()))) if self.zipped else 0
        return [{k: self.zipped[k][i] for k in names} for i in range(n)] or [{}]

    def count(self) -> int:
        """How many runs the spec expands into (without expanding it)."""
        n = math.prod(len(v) for v in self.grid.values())
        n *= len(self._zip_points()) * max(1, len(self._random_points)) * len(self.seeds)
        return n

    def iter_runs(self, identity: Identity | None = None) -> Iterator[RunSpec]:
        """The runs, lazily: fixed x grid x zip x random samples x seeds, in a deterministic order."""
        ident = identity or Identity(self.target, self.scenario)
        grid_names = list(self.grid)
        zip_points = self._zip_points()
        random_points = self._random_points or [{}]
        index = 0
        for combo in itertools.product(*(self.grid[n] for n in grid_names)):
            g = dict(zip(grid_names, combo, strict=True))
            for z in zip_points:
                for r in random_points:
                    params = {**self.fixed, **g, **z, **r}
                    for seed in self.seeds:
                        yield RunSpec(run_id=ident.of(params, seed), index=index, params=params, seed=int(seed))
                        index += 1

    @functools.cached_property
    def _positions(self) -> tuple[dict[str, dict[str, int]], dict[tuple[str, ...], int], dict[tuple[str, ...], int]]:
        grid = {name: {_key(v): i for i, v in enumerate(options)} for name, options in self.grid.items()}
        zips = {tuple(_key(z[k]) for k in self.zipped): i for i, z in enumerate(self._zip_points()) if z}
        names = list(self._random_points[0]) if self._random_points else []
        rand = {tuple(_key(r[k]) for k in names): i for i, r in enumerate(self._random_points)}
        return grid, zips, rand

    def locate(self, values: Mapping[str, Any], seed: Any, identity: Identity, run_id: str) -> int | None:
        """The index of the run of this spec that a record of ``values`` (its parameters) and ``seed`` with id
        ``run_id`` is, or None if it is none of them; costs a few lookups, not a pass over the spec. A parameter
        the record lacks is taken at the base's value (an older spec may have left it out)."""

        def value(name: str) -> str:
            return _key(values[name]) if name in values else _key(identity.base.get(name))

        if any(value(k) != _key(v) for k, v in self.fixed.items()):
            return None
        grid, zips, rand = self._positions
        position = 0
        for name, keys in grid.items():
            pos = keys.get(value(name))
            if pos is None:
                return None
            position = position * len(keys) + pos
        for table, names, size in (
            (zips, list(self.zipped), len(self._zip_points())),
            (rand, list(self._random_points[0]) if self._random_points else [], len(self._random_points)),
        ):
            if not names:
                continue
            pos = table.get(tuple(value(k) for k in names))
            if pos is None:
                return None
            position = position * size + pos
        if isinstance(seed, bool) or seed not in self.seeds:
            return None
        index = position * len(self.seeds) + self.seeds.index(seed)
        return index if identity.of(self.parameters_of(values, identity), seed) == run_id else None

    def parameters_of(self, values: Mapping[str, Any], identity: Identity) -> dict[str, Any]:
        """This spec's parameters as a record of ``values`` ran them: one the record lacks at the base's value."""
        return {k: values[k] if k in values else identity.base.get(k) for k in self.parameters()}

    def runs(self, identity: Identity | None = None) -> list[RunSpec]:
        """Every run, as a list (:meth:`iter_runs` for big sweeps)."""
        return list(self.iter_runs(identity))

    def validation_points(self) -> list[dict[str, Any]]:
        """The parameter sets to validate before a sweep starts: the fixed ones alone, with each distinct value of
        each grid axis, with each zip row, with each random distribution's extremes (or choices), and the first
        run's. Combinations of values are checked by each run itself (a run that fails is recorded as an error)."""
        points: list[dict[str, Any]] = [dict(self.fixed)]
        for name, values in self.grid.items():
            points += [{**self.fixed, name: v} for v in values]
        points += [{**self.fixed, **z} for z in self._zip_points() if z]
        for name, dist in self.random.items():
            if name in _RANDOM_KEYS:
                continue
            ((kind, arg),) = dist.items()
            extremes = [int(v) for v in arg] if kind == "integers" else list(arg)
            points += [{**self.fixed, name: v} for v in extremes]
        first = next(self.iter_runs(), None)
        if first is not None:
            points.append(first.params)
        unique: dict[str, dict[str, Any]] = {}
        for p in points:
            unique.setdefault(_key(p), p)
        return list(unique.values())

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
        return _digest(self.to_table())


def run_identifier(params: Mapping[str, Any], seed: int) -> str:
    """The identity of a run without a target's base (see :class:`Identity`)."""
    return Identity("", "").of(params, seed)


def _sample_random(table: Mapping[str, Any]) -> list[dict[str, Any]]:
    if not table:
        return []
    samples = table.get("samples")
    if not isinstance(samples, int) or isinstance(samples, bool) or not 1 <= samples <= 1_000_000:
        raise ConfigError(f"[random].samples = {show_value(samples)} must be an integer in [1, 1000000]")
    rng = np.random.default_rng(check_seed("[random].seed", table.get("seed", 0)))
    dists = {k: v for k, v in table.items() if k not in _RANDOM_KEYS}
    points: list[dict[str, Any]] = []
    seen: dict[str, int] = {}
    for i in range(samples):
        point: dict[str, Any] = {}
        for name, dist in dists.items():  # dict order is file order: deterministic
            point[name] = _draw(name, dist, rng)
        key = _key(point)
        if key in seen:
            raise ConfigError(
                f"[random] draws the same point twice (samples {seen[key] + 1} and {i + 1}: {point}); "
                "use fewer samples or wider distributions"
            )
        seen[key] = i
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
        lo, hi = _pair(name, kind, arg)
        return float(rng.uniform(lo, hi))
    if kind == "integers":
        lo, hi = _pair(name, kind, arg)
        if not all(isinstance(v, int) for v in arg):
            raise ConfigError(f"[random].{name}.integers needs [lo, hi] integers, got {arg!r}")
        return int(rng.integers(int(lo), int(hi), endpoint=True))
    if kind == "choice":
        if not isinstance(arg, list) or not arg:
            raise ConfigError(f"[random].{name}.choice must be a non-empty list, got {arg!r}")
        _no_repeats(f"[random].{name}.choice", arg)
        return arg[int(rng.integers(len(arg)))]
    raise ConfigError(f"[random].{name}: unknown distribution {kind!r}; valid: uniform, integers, choice")


def _pair(name: str, kind: str, arg: Any) -> tuple[float, float]:
    numbers = isinstance(arg, list) and all(isinstance(v, int | float) and not isinstance(v, bool) for v in arg)
    if not (numbers and len(arg) == 2):
        raise ConfigError(f"[random].{name}.{kind} needs [lo, hi] numbers, got {show_value(arg)}")
    lo, hi = float(arg[0]), float(arg[1])
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ConfigError(f"[random].{name}.{kind} needs finite [lo, hi], got {arg!r}")
    if hi < lo:
        raise ConfigError(f"[random].{name}: hi = {hi} is below lo = {lo}")
    return lo, hi


def _no_repeats(where: str, values: list[Any]) -> None:
    """Refuse a list holding one value twice (``[10, 10.0]`` is one push force), naming both entries."""
    seen: dict[str, int] = {}
    for i, v in enumerate(values):
        k = _key(v)
        if k in seen:
            j = seen[k]
            raise ConfigError(
                f"{where} lists one value twice: {show_value(values[j])} (entry {j + 1}) and {show_value(v)} "
                f"(entry {i + 1}); give each value once"
            )
        seen[k] = i


def _string(where: str, value: Any, *, empty: bool = False) -> str:
    if not isinstance(value, str) or (not empty and not value):
        what = "a string" if empty else "a non-empty string"
        raise ConfigError(f"{where} must be {what}, got {show_value(value)} ({kind_of(value)})")
    return value


def spec_from_table(table: Mapping[str, Any], *, source: str = "<table>") -> SweepSpec:
    check_keys(f"sweep spec {source}", table.keys(), _TABLES)
    sweep = table.get("sweep")
    if not isinstance(sweep, Mapping):
        raise ConfigError(f"sweep spec {source} needs a [sweep] table with name, target and scenario")
    check_keys(f"[sweep] of {source}", sweep.keys(), _SWEEP_KEYS)
    for key in ("name", "target", "scenario"):
        _string(f"[sweep].{key} in {source}", sweep.get(key))
    description = _string(f"[sweep].description in {source}", sweep.get("description", ""), empty=True)
    logs = sweep.get("logs", False)
    if not isinstance(logs, bool):
        raise ConfigError(
            f"[sweep].logs in {source} must be a boolean (true or false), got {show_value(logs)} ({kind_of(logs)})"
        )
    seeds = sweep.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds:
        raise ConfigError(f"[sweep].seeds in {source} must be a non-empty list of integers, got {show_value(seeds)}")
    for i, s in enumerate(seeds):
        check_seed(f"[sweep].seeds[{i}] in {source}", s)
    _no_repeats(f"[sweep].seeds in {source}", seeds)
    for key in ("fixed", "grid", "zip", "random"):
        if not isinstance(table.get(key, {}), Mapping):
            raise ConfigError(f"[{key}] in {source} must be a table, got {show_value(table[key])}")
    grid = dict(table.get("grid", {}))
    for name, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"[grid].{name} in {source} must be a non-empty list, got {show_value(values)}")
        _no_repeats(f"[grid].{name} in {source}", values)
    zipped = dict(table.get("zip", {}))
    lengths = {n: len(v) if isinstance(v, list) else -1 for n, v in zipped.items()}
    if any(n < 1 for n in lengths.values()) or len(set(lengths.values())) > 1:
        raise ConfigError(f"[zip] in {source} needs non-empty lists of one length, got lengths {lengths}")
    if zipped:
        rows = [{k: zipped[k][i] for k in zipped} for i in range(next(iter(lengths.values())))]
        _no_repeats(f"[zip] in {source} (its rows)", rows)
    fixed = dict(table.get("fixed", {}))
    random = dict(table.get("random", {}))
    tables = {"fixed": fixed, "grid": grid, "zip": zipped, "random": {k: 0 for k in random if k not in _RANDOM_KEYS}}
    where: dict[str, list[str]] = {}
    for tname, t in tables.items():
        for n in t:
            where.setdefault(n, []).append(f"[{tname}]")
    dupes = {n: w for n, w in where.items() if len(w) > 1}
    if dupes:
        raise ConfigError(
            f"parameter(s) set in more than one table of {source}: "
            + "; ".join(f"{n} in {' and '.join(w)}" for n, w in sorted(dupes.items()))
        )
    if "seed" in where:
        raise ConfigError("vary seeds with [sweep].seeds, not as a parameter named 'seed'")
    spec = SweepSpec(
        name=sweep["name"],
        target=sweep["target"],
        scenario=sweep["scenario"],
        seeds=tuple(int(s) for s in seeds),
        logs=logs,
        fixed=fixed,
        grid=grid,
        zipped=zipped,
        random=random,
        description=description,
    )
    if random:
        spec.count()  # draws the samples: validates the distributions before anything runs
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    path = Path(path)
    return spec_from_table(read_toml(path, "sweep spec"), source=str(path))
