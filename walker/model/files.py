"""Finding a robot's model files: in an installed package or in the repository.

A model folder ``<name>/`` holds ``<name>.xml`` (robot MJCF), ``scene.xml`` (robot + floor + keyframes) and
``<name>.urdf``. Installed wheels carry the repository's ``models/`` as ``walker/_models`` (pyproject's hatch
``force-include``); a source checkout has ``models/`` next to the ``walker`` package. Both places are searched, the
installed copy first. Every problem raises :class:`~walker.errors.ModelError` naming the path and what is wrong.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from walker.errors import ModelError

_PACKAGE_DIR = Path(__file__).resolve().parents[1]
SCENE_FILE = "scene.xml"


def model_search_paths() -> tuple[Path, ...]:
    """Folders that hold model folders, in search order: installed package data, then the repository."""
    return (_PACKAGE_DIR / "_models", _PACKAGE_DIR.parent / "models")


def available_models() -> list[str]:
    """Names of the model folders found on the search paths (folders that contain a ``scene.xml``)."""
    names: set[str] = set()
    for base in model_search_paths():
        if base.is_dir():
            names.update(p.parent.name for p in base.glob(f"*/{SCENE_FILE}"))
    return sorted(names)


@dataclass(frozen=True)
class RobotFiles:
    """The files of one model folder; all paths exist and are well-formed XML with the right root element."""

    name: str
    root: Path  # the model folder
    mjcf: Path  # robot MJCF (no floor)
    scene: Path  # MJCF with floor, light, contact sensors and the keyframes
    urdf: Path  # same kinematics and inertias for Pinocchio


def check_xml(path: Path, root_tag: str) -> ET.Element:
    """Parse ``path`` and check its root element; raise :class:`ModelError` naming the path otherwise."""
    if not path.is_file():
        raise ModelError(f"{path}: model file not found")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{path}: malformed XML: {exc}") from None
    if root.tag != root_tag:
        raise ModelError(f"{path}: root element is <{root.tag}>, expected <{root_tag}>")
    return root


def find_model(model: str | Path = "nao_like") -> RobotFiles:
    """Locate a model folder by name (``"nao_like"``) or by path to the folder, and check its files.

    Raises:
        ModelError: the name is unknown (the message lists the available models), a file is missing, or a file is
            not well-formed XML with the expected root element (``<mujoco>`` or ``<robot>``).
    """
    folder = _resolve_folder(model)
    name = folder.name
    files = RobotFiles(
        name=name, root=folder, mjcf=folder / f"{name}.xml", scene=folder / SCENE_FILE, urdf=folder / f"{name}.urdf"
    )
    check_xml(files.mjcf, "mujoco")
    check_xml(files.scene, "mujoco")
    check_xml(files.urdf, "robot")
    return files


def _resolve_folder(model: str | Path) -> Path:
    candidate = Path(model)
    if isinstance(model, Path) or candidate.is_absolute() or len(candidate.parts) > 1:
        if not candidate.is_dir():
            raise ModelError(f"{candidate}: model folder not found")
        return candidate.resolve()
    for base in model_search_paths():
        folder = base / str(model)
        if folder.is_dir():
            return folder
    searched = ", ".join(str(p) for p in model_search_paths())
    raise ModelError(
        f"unknown model {str(model)!r}; available models: {', '.join(available_models()) or 'none'} "
        f"(searched {searched})"
    )
