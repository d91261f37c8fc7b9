"""Shared fixtures: the compiled nao_like scene and its Pinocchio models (built once per test session)."""

from __future__ import annotations

import mujoco
import pytest

from walker.model import JointMap, find_model, load_pinocchio
from walker.sim.mujoco_model import load_mujoco


@pytest.fixture(scope="session")
def files():
    return find_model("nao_like")


@pytest.fixture(scope="session")
def mj_model() -> mujoco.MjModel:
    return load_mujoco("nao_like")


@pytest.fixture(scope="session")
def pin_urdf():
    return load_pinocchio("nao_like", source="urdf")


@pytest.fixture(scope="session")
def pin_mjcf():
    return load_pinocchio("nao_like", source="mjcf")


@pytest.fixture(scope="session")
def joint_map(mj_model, pin_urdf) -> JointMap:
    return JointMap.from_models(mj_model, pin_urdf)
