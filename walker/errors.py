"""The project's exception hierarchy.

Every error raised on user input is a :class:`WalkerError`; messages name the offending field, the value that was
given and what would have been valid, so a user can fix a config without reading the code.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any


class WalkerError(Exception):
    """Base class of every error walker raises on purpose."""


class ConfigError(WalkerError, ValueError):
    """A parameter, option or config value is missing, unknown or out of range."""


class ModelError(WalkerError):
    """A robot model file is missing or malformed, or two model formats disagree."""


class SimulationError(WalkerError):
    """The simulator produced something unusable (NaN, divergence, time running backwards)."""


class DivergenceError(SimulationError):
    """MuJoCo reported BADQPOS/BADQVEL/BADQACC or reset its state."""


def check_finite(field: str, value: Any) -> None:
    """Raise :class:`ConfigError` if ``value`` (scalar or array-like) holds NaN or inf."""
    if isinstance(value, int | float) and math.isfinite(value):
        return  # fast path: Footstep validates six scalars per footstep, and plans are rebuilt per tick
    if isinstance(value, tuple) and all(type(v) is float and math.isfinite(v) for v in value):
        return  # fast path: a step adjuster's (dx, dy) request, every engaged tick
    import numpy as np

    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        if arr.size == 1:
            raise ConfigError(f"{field} must be finite, got {value!r}")
        bad = int(np.sum(~np.isfinite(arr)))
        raise ConfigError(f"{field} must be finite everywhere; {bad} of {arr.size} entries are NaN or inf")


def check_range(
    field: str,
    value: float,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """Validate ``lo <= value <= hi`` (bounds optionally open) and return ``value`` as float.

    Raises:
        ConfigError: naming ``field``, the value and the valid range.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{field} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(f"{field} must be a finite number, got {value!r}")
    ok = True
    if lo is not None:
        ok &= v > lo if lo_open else v >= lo
    if hi is not None:
        ok &= v < hi if hi_open else v <= hi
    if not ok:
        left = "(" if lo_open or lo is None else "["
        right = ")" if hi_open or hi is None else "]"
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        u = f" {unit}" if unit else ""
        raise ConfigError(f"{field} = {value!r}{u} is out of range; valid range is {left}{lo_s}, {hi_s}{right}{u}")
    return v


def check_choice(field: str, value: Any, choices: Iterable[Any]) -> Any:
    """Validate that ``value`` is one of ``choices``; the message lists them all."""
    options = list(choices)
    if value not in options:
        raise ConfigError(
            f"{field} = {value!r} is not a valid choice; valid choices: " + ", ".join(repr(c) for c in options)
        )
    return value


def check_keys(where: str, given: Iterable[str], valid: Iterable[str]) -> None:
    """Reject unknown keys in a config table, listing the valid ones."""
    valid_set = sorted(set(valid))
    unknown = sorted(set(given) - set(valid_set))
    if unknown:
        raise ConfigError(f"unknown key(s) in {where}: {', '.join(unknown)}; valid keys: {', '.join(valid_set)}")
