"""Build hook: compiles ``walker._native`` (the C++ kernels in ``native/``) with the machine's C++ compiler.

Hatchling runs it for wheels and editable installs alike; ``python hatch_build.py`` rebuilds the module in place
(``make native`` does). The compiler is ``$CXX`` or ``c++``; the flags keep floating point as written
(no fused multiply-adds, no fast-math), so a log is the same on any machine of one architecture.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import sysconfig
from pathlib import Path

ROOT = Path(__file__).resolve().parent
SOURCES = sorted((ROOT / "native").glob("*.[ch]pp"))
# -O3 without fast-math reorders no floating-point operation; -DNDEBUG drops pybind11's debug checks (its GIL
# check on every reference count change)
FLAGS = [
    *("-O3", "-DNDEBUG", "-ffp-contract=off"),
    *("-std=c++17", "-shared", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra"),
]


def target() -> Path:
    return ROOT / "walker" / ("_native" + sysconfig.get_config_var("EXT_SUFFIX"))


def build(force: bool = False) -> Path:
    """Compile the module unless it is newer than every source; returns its path."""
    out = target()
    if not force and out.exists() and all(out.stat().st_mtime >= s.stat().st_mtime for s in SOURCES):
        return out
    import pybind11

    cxx = shlex.split(os.environ.get("CXX", "c++"))
    includes = [f"-I{pybind11.get_include()}", f"-I{sysconfig.get_paths()['include']}"]
    cmd = [*cxx, *FLAGS, *includes, str(ROOT / "native" / "module.cpp"), "-o", str(out)]
    print("walker: building the native kernels:", shlex.join(cmd), file=sys.stderr)
    try:
        subprocess.run(cmd, check=True)
    except FileNotFoundError as exc:
        raise SystemExit(
            f"walker: no C++ compiler {cxx[0]!r} for the native kernels (walker._native): install g++ or clang++ "
            "(C++17), or name one in $CXX"
        ) from exc
    return out


try:
    from hatchling.builders.hooks.plugin.interface import BuildHookInterface
except ImportError:  # running as a script outside a build
    BuildHookInterface = object  # type: ignore[assignment,misc]


class NativeBuildHook(BuildHookInterface):  # type: ignore[misc]
    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict) -> None:
        out = build()
        build_data["pure_python"] = False
        build_data["infer_tag"] = True
        if version != "editable":
            build_data["force_include"][str(out)] = f"walker/{out.name}"


if __name__ == "__main__":
    print(build(force="--force" in sys.argv))
