"""Batch sweeps: specs (TOML), a runner on concurrent.futures (process pool or Dask), resumable results."""

from walker.sweep.runner import SweepOutcome, execute_run, run_sweep
from walker.sweep.spec import RunSpec, SweepSpec, load_spec, spec_from_table
from walker.sweep.store import ResultStore, read_summary

__all__ = [
    "ResultStore",
    "RunSpec",
    "SweepOutcome",
    "SweepSpec",
    "execute_run",
    "load_spec",
    "read_summary",
    "run_sweep",
    "spec_from_table",
]
