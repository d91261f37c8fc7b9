"""Run logs as Parquet files: one column per signal, the run's metadata (config, seed, provenance) in the file.

Parquet (zstd) keeps metadata next to the data, round-trips floats bit-exactly, reads straight into pandas and
reads single columns cheaply; that is why logs use it rather than CSV or NPZ.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from walker.errors import ConfigError

METADATA_KEY = b"walker"


def write_log(path: str | os.PathLike[str], columns: Mapping[str, Any], metadata: Mapping[str, Any]) -> Path:
    """Write ``columns`` (equal-length 1-D arrays) and ``metadata`` (JSON-serialisable) atomically to ``path``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    lengths = {name: len(np.asarray(col)) for name, col in columns.items()}
    if len(set(lengths.values())) > 1:
        raise ConfigError(f"log columns have different lengths: {lengths}")
    table = pa.table({name: np.asarray(col) for name, col in columns.items()})
    meta = json.dumps(metadata, sort_keys=True, default=_json_default).encode()
    table = table.replace_schema_metadata({METADATA_KEY: meta})
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(table, tmp, compression="zstd")
    os.replace(tmp, path)
    return path


def read_log(path: str | os.PathLike[str]) -> tuple[Any, dict[str, Any]]:
    """Read a log written by :func:`write_log`; returns ``(pandas.DataFrame, metadata)``."""
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"log file not found: {path}")
    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(METADATA_KEY)
    meta = json.loads(raw) if raw else {}
    return table.to_pandas(), meta


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
