"""Provenance attached to every result: git commit, library versions, platform.

Nothing time-dependent goes in here, so that the same scenario and seed give the same file, bit for bit.
"""

from __future__ import annotations

import functools
import importlib.metadata
import platform
import subprocess
from pathlib import Path
from typing import Any

_LIBRARIES = ("walker", "numpy", "scipy", "mujoco", "pin", "pyarrow", "pandas")


@functools.cache
def git_commit() -> str:
    """The repository's HEAD commit (with ``-dirty`` if the tree has changes), or ``unknown`` outside git."""
    root = Path(__file__).resolve().parent.parent
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True, timeout=5
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
            timeout=5,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return sha + ("-dirty" if dirty else "")


@functools.cache
def library_versions() -> dict[str, str]:
    versions = {}
    for name in _LIBRARIES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def provenance() -> dict[str, Any]:
    """A JSON-serialisable record of where a result came from."""
    return {
        "git_commit": git_commit(),
        "versions": library_versions(),
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
