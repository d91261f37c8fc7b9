"""Shared fixtures: the shipped robot descriptions, built once per session (Pinocchio and MuJoCo), and a helper
that writes a changed copy of a description."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from walker.robots import load_robot, shipped_robots

REPO = Path(__file__).resolve().parents[2]
SHIPPED = ("nao_like", "talos", "g1", "romeo")


def toml_of(name: str) -> str:
    return (REPO / "models" / name / "robot.toml").read_text()


@pytest.fixture
def write_description(tmp_path):
    """``write(name, *substitutions)``: the shipped description ``name`` with each (pattern, replacement) regex
    substitution applied (each must match), written to a fresh folder; returns the file's path. Relative paths
    of nao_like's description are made absolute so that the copy finds its model files."""

    def write(name: str, *substitutions: tuple[str, str]) -> Path:
        text = toml_of(name)
        if name == "nao_like":
            folder = REPO / "models" / "nao_like"
            text = text.replace('"scene.xml"', f'"{folder / "scene.xml"}"').replace(
                '"nao_like.urdf"', f'"{folder / "nao_like.urdf"}"'
            )
        for pattern, replacement in substitutions:
            text, n = re.subn(pattern, replacement, text, flags=re.MULTILINE)
            assert n > 0, f"{pattern!r} does not occur in {name}'s description"
        folder = tmp_path / name
        folder.mkdir(exist_ok=True)
        path = folder / "robot.toml"
        path.write_text(text)
        return path

    return write


@pytest.fixture(scope="session")
def robots():
    """name -> walker.robots.Robot of every shipped description."""
    paths = shipped_robots()
    assert set(SHIPPED) == set(paths), f"shipped descriptions: {sorted(paths)}"
    return {name: load_robot(paths[name]) for name in SHIPPED}


@pytest.fixture(scope="session")
def mujoco_robots(robots):
    """name -> walker.sim.robot_model.MujocoRobot of every shipped description."""
    from walker.sim.robot_model import build_mujoco

    return {name: build_mujoco(robot.description) for name, robot in robots.items()}
