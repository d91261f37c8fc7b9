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


class OutputError(WalkerError):
    """A file or folder cannot be written: the path is unwritable, names the wrong kind of thing, or the disk is
    full. The message names the path."""


class DataError(WalkerError):
    """An input file (a run log, a sweep's summary or run record) is missing, empty, truncated, corrupt or not the
    kind of file the command reads. The message names the file."""


class ModelError(WalkerError):
    """A robot model file is missing or malformed, or two model formats disagree."""


class SimulationError(WalkerError):
    """The simulator produced something unusable (NaN, divergence, time running backwards)."""


class DivergenceError(SimulationError):
    """The controller's own state became NaN or inf: the loop it closes is unstable (an observer or preview gain
    that does not stabilize this plant, say). The run drivers end the run with status ``diverged`` and this
    message as its reason; ``columns`` may hold the log up to the tick before."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.columns: dict[str, Any] | None = None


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
    if isinstance(value, str | bytes | bool):  # float("100") and float(True) would pass: numbers only from numbers
        raise ConfigError(f"{field} must be a number, got {show_value(value)} ({kind_of(value)})")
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


SEED_LIMIT = 2**63
"""Seeds are integers in [0, 2**63): a seed is stored in the int64 ``seed`` column of a sweep's summary.parquet
and in the run logs, the widest integer Parquet, Arrow and pandas hold exactly (NumPy's generators would take any
non-negative integer)."""


def check_seed(field: str, value: Any) -> int:
    """Validate a seed (an integer, not a boolean, in [0, 2**63)) and return it."""
    import numpy as np

    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise ConfigError(f"{field} = {show_value(value)} must be an integer in [0, 2**63), got {kind_of(value)}")
    if not 0 <= int(value) < SEED_LIMIT:
        raise ConfigError(f"{field} = {value} is out of range; valid range is [0, 2**63)")
    return int(value)


def show_value(value: Any) -> str:
    """A value as a user wrote it in TOML or on the command line: ``true``, ``'100'``, ``1.5``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def kind_of(value: Any) -> str:
    """What a value is, in words for an error message: ``a string``, ``a boolean``, ``an integer``."""
    import numpy as np

    if isinstance(value, bool | np.bool_):
        return "a boolean"
    if isinstance(value, int | np.integer):
        return "an integer"
    if isinstance(value, float | np.floating):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, dict):
        return "a table"
    return f"a {type(value).__name__}"
