"""The compiled stages of the walker's tick, ``walker._native``: the estimator's floating-base kinematics, the
whole-body IK and the servo targets.

The module is C++ over Pinocchio, Eigen and ProxQP (``native/``, docs/native.md), built in place by ``make native``
against this environment's packages. :func:`load` imports it and refuses a module that would not run what its
sources say: one that is missing, one older than a source in ``native/`` (in a source checkout), or one compiled
against another Pinocchio than the one installed (its model serialisation and its library would not match).
"""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType

import pinocchio as pin  # before the module: it links the same libpinocchio

from walker.errors import ConfigError

_MODULE = "walker._native"
_loaded: ModuleType | None = None


def _sources(built: Path) -> list[Path]:
    root = built.parent.parent / "native"
    if not root.is_dir():  # an installed package: no sources to compare with
        return []
    return sorted(p for p in root.iterdir() if p.suffix in (".cpp", ".hpp"))


def load() -> ModuleType:
    """The compiled module, checked as the module docstring says (a :class:`ConfigError` that says to run
    ``make native`` otherwise); the checks run once per process."""
    global _loaded
    if _loaded is not None:
        return _loaded
    try:
        module = importlib.import_module(_MODULE)
    except ImportError as exc:
        raise ConfigError(
            f"the compiled stages ({_MODULE}) are not built or do not load ({exc}): run `make native`"
        ) from exc
    built = Path(module.__file__ or "")
    if built.is_file():
        newer = [p.name for p in _sources(built) if p.stat().st_mtime > built.stat().st_mtime]
        if newer:
            raise ConfigError(
                f"the compiled stages ({_MODULE}) are older than their sources ({', '.join(newer)}): run `make native`"
            )
    if module.PINOCCHIO_VERSION != pin.__version__:
        raise ConfigError(
            f"the compiled stages ({_MODULE}) were built against Pinocchio {module.PINOCCHIO_VERSION}, "
            f"this environment has {pin.__version__}: run `make native`"
        )
    _loaded = module
    return module
