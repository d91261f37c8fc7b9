"""Which robot a name or a path means.

A robot is named by a scenario's ``sim.model`` (``walker walk --robot``): the name of a shipped description
(``models/<name>/robot.toml``) or the path of a description, a ``robot.toml`` file or a folder holding one.
:func:`robot_path` resolves it, with an error that names the parameter and what is valid.
"""

from __future__ import annotations

from pathlib import Path

from walker.errors import ConfigError

DESCRIPTION_FILE = "robot.toml"


def shipped_robots() -> dict[str, Path]:
    """Name -> path of the ``robot.toml`` of every model folder shipped with walker."""
    from walker.model.files import model_search_paths

    found: dict[str, Path] = {}
    for base in model_search_paths():
        if base.is_dir():
            for p in sorted(base.glob(f"*/{DESCRIPTION_FILE}")):
                found.setdefault(p.parent.name, p)
    return found


def robot_path(model: object, where: str = "sim.model") -> Path:
    """The ``robot.toml`` that ``model`` (a shipped name, a description file or its folder) means."""
    if not isinstance(model, str) or not model:
        raise ConfigError(f"{where} must be a robot name or the path of a robot description, got {model!r}")
    shipped = shipped_robots()
    if model in shipped:
        return shipped[model]
    p = Path(model).expanduser()
    if p.is_dir() and (p / DESCRIPTION_FILE).is_file():
        return p / DESCRIPTION_FILE
    if p.is_file() and p.suffix == ".toml":
        return p
    if p.is_dir():
        why = f"the folder {str(p)!r} has no {DESCRIPTION_FILE}"
    elif p.exists():
        why = f"{str(p)!r} is not a .toml file"
    elif "/" in model or model.endswith(".toml"):
        why = f"no such file or folder {str(p)!r}"
    else:
        why = "no shipped robot of that name"
    raise ConfigError(
        f"{where} = {model!r} is not a robot: {why}; valid: a shipped robot ({', '.join(map(repr, shipped))}) or "
        f"the path of a robot description (a {DESCRIPTION_FILE}, or a folder holding one; docs/robots.md)"
    )
