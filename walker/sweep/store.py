"""Sweep results on disk, written so that no finished run is ever lost or counted twice.

Every finished run is one small JSON file ``runs/<run_id>.json``, written to a temporary name, flushed to disk and
renamed into place: a rename is atomic, so a killed process leaves either the whole record or none. The summary
table ``summary.parquet`` is rebuilt from those records (also through a temporary file and a rename), so it can be
regenerated at any time and never holds a half-written row.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from walker.errors import ConfigError

# columns that differ between otherwise identical runs (timing) stay in the per-run records, not the summary
_VOLATILE = ("wall_s", "worker")


def _atomic_write(path: Path, payload: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(payload)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class ResultStore:
    def __init__(self, out_dir: str | Path) -> None:
        self.root = Path(out_dir)
        self.runs_dir = self.root / "runs"
        self.logs_dir = self.root / "logs"

    @property
    def summary_path(self) -> Path:
        return self.root / "summary.parquet"

    def prepare(self, spec_table: dict[str, Any], fingerprint: str, *, resume: bool) -> None:
        """Create the folder; on resume check it belongs to the same spec, otherwise refuse to mix sweeps."""
        self.root.mkdir(parents=True, exist_ok=True)
        self.runs_dir.mkdir(exist_ok=True)
        meta_path = self.root / "sweep.json"
        finished = self.finished_ids()
        if meta_path.exists():
            old = json.loads(meta_path.read_text())
            if old.get("fingerprint") != fingerprint and finished:
                raise ConfigError(
                    f"{self.root} holds results of a different sweep spec "
                    f"({old.get('spec', {}).get('sweep', {}).get('name')!r}); use another --out"
                )
        if finished and not resume:
            raise ConfigError(
                f"{self.root} already holds {len(finished)} finished run(s); pass --resume to "
                f"continue that sweep or choose another --out"
            )
        _atomic_write(
            meta_path,
            json.dumps(
                {"fingerprint": fingerprint, "spec": spec_table}, indent=2, sort_keys=True, default=str
            ).encode(),
        )

    def finished_ids(self) -> set[str]:
        if not self.runs_dir.is_dir():
            return set()
        return {p.stem for p in self.runs_dir.glob("*.json")}

    def record(self, row: dict[str, Any]) -> None:
        _atomic_write(self.runs_dir / f"{row['run_id']}.json", json.dumps(row, sort_keys=True, default=str).encode())

    def rows(self) -> list[dict[str, Any]]:
        rows = [json.loads(p.read_text()) for p in self.runs_dir.glob("*.json")]
        rows.sort(key=lambda r: r["index"])
        return rows

    def write_summary(self) -> Path:
        """Rebuild ``summary.parquet`` from the run records: one row per run, in sweep order."""
        import pandas as pd

        rows = [{k: v for k, v in r.items() if k not in _VOLATILE} for r in self.rows()]
        frame = pd.DataFrame(rows)
        tmp = self.summary_path.with_name(f".summary.{os.getpid()}.tmp")
        frame.to_parquet(tmp, index=False, compression="zstd")
        os.replace(tmp, self.summary_path)
        return self.summary_path


def read_summary(sweep_dir: str | Path) -> Any:
    """The summary table of a sweep folder as a pandas DataFrame."""
    import pandas as pd

    path = Path(sweep_dir) / "summary.parquet"
    if not path.is_file():
        raise ConfigError(f"no summary.parquet in {sweep_dir}: is it a sweep folder?")
    return pd.read_parquet(path)
