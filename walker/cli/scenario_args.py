"""Command-line options shared by the commands that run scenarios (``walker walk``, ``walker push``): a scenario,
the robot, plus overrides.

``--robot NAME|PATH`` is the scenario's ``sim.model``: a shipped robot or a robot description; its default gait and
derived settings are the defaults of whatever the scenario and the other options leave alone.

``--duration`` is the length of the run in every command. A parameter may be set once: by its own flag
(``--force 100``) or by ``--set push.force=100``, not both, and ``--set`` not twice for one name (the error names
both sources). ``--set`` values are TOML literals: ``true`` and ``false`` are booleans, ``1e-5`` a number,
``"100"`` a string (which a number field refuses); a bare word such as ``pelvis`` is a string.
"""

from __future__ import annotations

import argparse
import tomllib
from typing import Any

from walker.errors import ConfigError

# option dest -> dotted scenario parameter
GAIT_OPTIONS = {
    "speed_x": "gait.speed_x",
    "speed_y": "gait.speed_y",
    "turn": "gait.turn_rate",
    "step_duration": "gait.step_duration",
    "duration": "duration",
    "seed": "seed",
    "robot": "sim.model",
}


def add_robot_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--robot",
        default=None,
        metavar="NAME|PATH",
        help="the robot (sim.model): a shipped one (nao_like, talos, g1) or a robot description, a robot.toml or "
        "its folder (docs/robots.md); default: the scenario's (nao_like)",
    )


def add_gait_options(p: argparse.ArgumentParser, *, duration_aliases: tuple[str, ...] = ()) -> None:
    p.add_argument("--scenario", default=None, help="scenario name (experiments/NAME.toml) or a .toml path")
    add_robot_option(p)
    p.add_argument("--speed-x", dest="speed_x", type=float, default=None, help="forward speed [m/s]")
    p.add_argument("--speed-y", dest="speed_y", type=float, default=None, help="lateral speed [m/s], + = left")
    p.add_argument("--turn", type=float, default=None, help="turn rate [rad/s], + = counter-clockwise")
    p.add_argument("--step-duration", dest="step_duration", type=float, default=None, help="step duration [s]")
    p.add_argument(
        "--duration",
        *duration_aliases,
        dest="duration",
        type=float,
        default=None,
        help="length of the run [s]",
    )
    p.add_argument("--seed", type=int, default=None, help="seed of the sensor noise")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override any scenario parameter, e.g. --set walker.R=1e-5 (repeatable)",
    )
    p.add_argument("--out", required=True, help="output folder")


def parse_value(text: str) -> Any:
    """A TOML literal (number, boolean, string, array), else the plain string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def flag_of(dest: str) -> str:
    """The option of an argparse ``dest`` (``speed_x`` -> ``--speed-x``)."""
    return "--" + dest.replace("_", "-")


def overrides(args: argparse.Namespace, mapping: dict[str, str]) -> dict[str, Any]:
    """The dotted-name changes the flags in ``mapping`` (dest -> parameter) and ``--set`` ask for; a parameter
    set twice is refused, naming both sources."""
    changes: dict[str, Any] = {}
    sources: dict[str, str] = {}

    def put(name: str, value: Any, source: str) -> None:
        if name in sources:
            raise ConfigError(f"{name} is set twice: by {sources[name]} and by {source}; give it once")
        changes[name] = value
        sources[name] = source

    for dest, name in mapping.items():
        value = getattr(args, dest, None)
        if value is not None:
            put(name, value, f"{flag_of(dest)} {value:g}" if isinstance(value, float) else f"{flag_of(dest)} {value}")
    for item in args.overrides:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ConfigError(f"--set {item!r} must look like NAME=VALUE, e.g. --set walker.R=1e-5")
        put(name.strip(), parse_value(value.strip()), f"--set {item}")
    return changes


def build_scenario(args: argparse.Namespace, mapping: dict[str, str], base: dict[str, Any] | None = None) -> Any:
    """The scenario of ``--scenario`` (or the default) with ``base`` (a command's own defaults), then the flags and
    ``--set`` applied and validated."""
    from walker.experiments.scenario import Scenario, load_scenario

    scenario = load_scenario(args.scenario) if args.scenario else Scenario()
    changes = {**(base or {}), **overrides(args, mapping)}
    return scenario.with_params(changes) if changes else scenario
