"""The compiled kernels (``walker._native``, C++ in ``native/``): a Pinocchio model exported to them.

The kernels have kinematics of their own: joint and frame placements, the CoM, LOCAL_WORLD_ALIGNED frame
Jacobians, the CoM Jacobian and static generalised forces of a free-flyer robot whose other joints are revolute
or prismatic (every humanoid the walker supports). They are built from the Pinocchio model, joint by joint, and
the tests hold them to Pinocchio's results. The whole-body IK runs its solve loop on them
(``IKConfig.backend = "native"``): the loop's numerics are the Python class's, without the cost of a Python
call per small operation. So does the state estimator's tick (``EstimatorConfig.backend = "native"``,
native/estimator.hpp). Two more kernels need no robot model: the LIPM pattern's observer and preview law
(native/lipm.hpp, ``DelayedObserver(..., backend="native")`` and the walking controller's preview step; they sum
in index order where numpy's products go to BLAS) and the feet point masses' terms (native/feet.hpp,
``walker.control.foot_masses.feet_terms_kernel``, bit for bit the Python code's). ``WalkerConfig.kernels``
selects all of them at once.

The module is compiled when the package is installed (``pip install -e .``, the Makefile's set-up) by the build
hook ``hatch_build.py``; ``make native`` rebuilds it after an edit of ``native/``.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pinocchio as pin

from walker.errors import ConfigError, ModelError

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
_FREE_FLYER, _REVOLUTE, _PRISMATIC = 0, 1, 2


def load() -> ModuleType:
    """The compiled module; a clear error if it was not built, or (in a source checkout) was built from older
    sources than ``native/`` holds now (a stale module would run other numbers than its sources say)."""
    try:
        module = importlib.import_module("walker._native")
    except ImportError as exc:
        raise ConfigError(
            "the native kernels (walker._native) are not built: run `make native` (or `pip install -e .`), "
            "or set backend = 'python'"
        ) from exc
    built = Path(module.__file__ or "")
    sources = built.parent.parent / "native"
    if sources.is_dir() and built.is_file():
        newer = [p.name for p in sorted(sources.glob("*.[ch]pp")) if p.stat().st_mtime > built.stat().st_mtime]
        if newer:
            raise ConfigError(
                f"the native kernels (walker._native) are older than their sources ({', '.join(newer)}): "
                "run `make native`"
            )
    return module


def available() -> bool:
    """True if the compiled module imports."""
    try:
        load()
    except ConfigError:
        return False
    return True


def _joint(j: Any) -> tuple[int, tuple[float, float, float]]:
    """(type code, axis) of a Pinocchio joint model."""
    name = j.shortname()
    if name == "JointModelFreeFlyer":
        return _FREE_FLYER, (0.0, 0.0, 1.0)
    for prefix, code in (("JointModelR", _REVOLUTE), ("JointModelP", _PRISMATIC)):
        if name in (prefix + "X", prefix + "Y", prefix + "Z"):
            return code, _AXES[name[-1]]
    if name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        code = _REVOLUTE if name.startswith("JointModelRevolute") else _PRISMATIC
        axis = np.asarray(j.extract().axis, dtype=float)
        return code, (float(axis[0]), float(axis[1]), float(axis[2]))
    raise ModelError(
        f"joint model {name} is not supported by the native kernels (free flyer, revolute and prismatic joints "
        f"are); use backend = 'python'"
    )


def native_model(model: pin.Model) -> Any:
    """The kernels' copy of ``model``: joints (parents first), body inertias (mass and CoM), frames."""
    mod = load()
    nj = model.njoints
    types, axes = np.zeros(nj, dtype=np.int32), np.zeros((nj, 3))
    for j in range(1, nj):
        types[j], axes[j] = _joint(model.joints[j])
    placements = [model.jointPlacements[j] for j in range(nj)]
    inertias = [model.inertias[j] for j in range(nj)]
    frames = list(model.frames)
    return mod.Model(
        nq=model.nq,
        nv=model.nv,
        parents=np.array(model.parents, dtype=np.int32),
        types=types,
        axes=axes,
        rotations=np.array([M.rotation for M in placements]),
        translations=np.array([M.translation for M in placements]),
        iq=np.array([max(model.idx_qs[j], 0) for j in range(nj)], dtype=np.int32),
        iv=np.array([max(model.idx_vs[j], 0) for j in range(nj)], dtype=np.int32),
        masses=np.array([inertia.mass for inertia in inertias]),
        levers=np.array([inertia.lever for inertia in inertias]),
        frame_parents=np.array([f.parentJoint for f in frames], dtype=np.int32),
        frame_rotations=np.array([f.placement.rotation for f in frames]),
        frame_translations=np.array([f.placement.translation for f in frames]),
    )
