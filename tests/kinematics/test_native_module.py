"""The compiled stage's loader refuses a module that would not run what its sources say, with what to do."""

from __future__ import annotations

import os

import pinocchio as pin
import pytest

from walker.errors import ConfigError
from walker.kinematics import WholeBodyIK, example_robot, native


def test_a_module_older_than_a_source_is_refused_naming_it(stale_native_module):
    built, _ = stale_native_module("ik.cpp")
    with pytest.raises(ConfigError, match=r"older than their sources \(ik\.cpp\): run `make native`"):
        native.load()
    os.utime(built, (3000.0, 3000.0))  # rebuilt: accepted
    assert native.load().__file__ == str(built)


def test_a_missing_module_or_another_pinocchio_is_refused(monkeypatch, stale_native_module):
    _, module = stale_native_module("servo.hpp")
    module.PINOCCHIO_VERSION = "0.0.1"
    os.utime(module.__file__, (3000.0, 3000.0))
    with pytest.raises(ConfigError, match=rf"built against Pinocchio 0\.0\.1, this environment has {pin.__version__}"):
        native.load()

    def missing(name):
        raise ImportError(f"No module named {name!r}")

    monkeypatch.setattr(native.importlib, "import_module", missing)
    talos = example_robot("talos")
    from walker.kinematics import IKConfig

    cfg = IKConfig(talos.left_sole, talos.right_sole, talos.torso)
    with pytest.raises(ConfigError, match=r"\(walker\._native\) are not built or do not load .*: run `make native`"):
        WholeBodyIK(talos.kinematics, cfg, talos.q_stand)


def test_the_module_in_use_is_current_and_built_against_this_pinocchio():
    module = native.load()
    assert module.PINOCCHIO_VERSION == pin.__version__
    assert {"IKSolver", "ServoStage", "BaseKinematics", "box_qp"} <= set(dir(module))
