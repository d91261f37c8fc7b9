"""The scenario parameters a robot's description sets, and how they follow a change of robot.

The robot a scenario runs (``sim.model``, a shipped name or a description's path) sets the defaults of

* its default gait: ``gait.speed_x``, ``gait.step_duration``, ``gait.double_support`` and ``gait.step_width``
  (the description's ``[gait]``; the stand's distance between the sole frames where it gives no width);
* the walker settings derived from it (:mod:`walker.robots.derive`, with the description's ``[walker]``
  overrides): ``walker.control_dt``, ``com_height``, ``horizon``, ``step_height``, ``zmp_heel``, ``zmp_toe``,
  ``zmp_inward``, ``zmp_path_stride``, ``foot_mass`` and ``foot_mass_height``;
* the balance strategies' step-adjustment limits and triggers scaled to it (:func:`walker.robots.derive.
  derive_balance`): ``balance.limits.max_dx``, ``max_dy``, ``min_width``, ``max_width``, ``max_length``,
  ``balance.lunge.threshold``, ``balance.capture_point.threshold`` and ``release``;
* its physics step ``sim.physics_dt`` (the description's ``physics.timestep``) and the body a push goes to,
  ``push.body`` (its root body).

A scenario is built in layers, each over the one before: the scenario tables' own defaults (which are
nao_like's), the robot's, the scenario file's, a command's own and the command line's (``--set`` and flags).
When a scenario's robot changes (:meth:`walker.experiments.scenario.Scenario.with_params` with ``sim.model``), a
parameter that is still at the old robot's default takes the new robot's; one that a layer above gave a value
of its own keeps it.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def robot_parameters(model: str) -> dict[str, Any]:
    """Dotted scenario parameter -> the value the robot ``model`` gives it (module docstring)."""
    from walker.robots import known_robot
    from walker.robots.derive import derive_balance

    extras = known_robot(model).extras
    gait = extras.gait
    out: dict[str, Any] = {
        "gait.speed_x": gait.speed,
        "gait.step_duration": gait.step_duration,
        "gait.double_support": gait.double_support,
        "gait.step_width": gait.step_width or extras.geometry.stance_width,
    }
    out.update({f"walker.{k}": v for k, v in extras.settings.walker_config_fields().items()})
    out.update({f"balance.{k}": v for k, v in derive_balance(extras.geometry).items()})
    out["sim.physics_dt"] = extras.physics.timestep
    out["push.body"] = extras.root_body
    return out


def follow_robot(flat: Mapping[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    """``changes`` to a scenario whose parameters are ``flat``, plus, when they change ``sim.model``, the new
    robot's value of every robot parameter that ``changes`` leaves alone and that is still at the old robot's."""
    before, after = flat["sim.model"], changes.get("sim.model", flat["sim.model"])
    if not isinstance(after, str) or after == before:
        return dict(changes)  # no change of robot (a malformed one is refused by the scenario, naming it)
    old, new = robot_parameters(before), robot_parameters(after)
    out = dict(changes)
    for key, value in new.items():
        if key not in changes and flat[key] == old[key]:
            out[key] = value
    return out


def with_robot_defaults(table: Mapping[str, Any], default_model: str) -> dict[str, Any]:
    """A scenario file's nested ``table`` with the defaults of the robot it names (``sim.model``, else
    ``default_model``) filled in wherever the table gives no value of its own."""
    sim = table.get("sim")
    model = sim.get("model", default_model) if isinstance(sim, Mapping) else default_model
    if not isinstance(model, str) or model == default_model:
        return dict(table)
    out = dict(table)
    for key, value in robot_parameters(model).items():
        _set_default(out, key, value)
    return out


def _set_default(table: dict[str, Any], key: str, value: Any) -> None:
    """Give the dotted ``key`` of the nested ``table`` ``value`` unless it has one (the tables on the way are
    copied, not changed)."""
    *sections, leaf = key.split(".")
    node = table
    for name in sections:
        child = node.get(name, {})
        if not isinstance(child, Mapping):
            return  # a malformed table: the scenario refuses it, naming it
        node[name] = node = dict(child)
    node.setdefault(leaf, value)
