"""Machine facts printed next to every benchmark."""

from __future__ import annotations

import os
import platform
from pathlib import Path

from walker.provenance import git_commit, library_versions


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_markdown() -> str:
    v = library_versions()
    rows = [
        ("CPU", cpu_model()),
        ("cores visible", str(os.cpu_count())),
        ("OS", f"{platform.system()} {platform.release()}"),
        ("Python", f"{platform.python_implementation()} {platform.python_version()}"),
        ("numpy / scipy", f"{v.get('numpy')} / {v.get('scipy')}"),
        ("git commit", git_commit()),
    ]
    return "\n".join(["| | |", "|---|---|", *(f"| {k} | {val} |" for k, val in rows)])
