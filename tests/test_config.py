"""Dataclass trees from tables: unknown keys, coercion, flattening, overrides."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from walker.config import flatten, from_dict, override, parameter_names, to_dict
from walker.errors import ConfigError, check_range


@dataclass(frozen=True)
class Inner:
    force: float = 10.0  # [N]
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        check_range("push.force", self.force, 0.0, 100.0, unit="N")


@dataclass(frozen=True)
class Outer:
    seed: int = 0
    push: Inner = field(default_factory=Inner)


def test_round_trip_and_coercion():
    cfg = from_dict(Outer, {"seed": 3, "push": {"force": 20, "point": [0, 0, 0.1]}})
    assert cfg == Outer(3, Inner(20.0, (0, 0, 0.1)))
    assert isinstance(cfg.push.force, float)
    assert from_dict(Outer, to_dict(cfg)) == cfg
    assert flatten(cfg) == {"seed": 3, "push.force": 20.0, "push.point": [0, 0, 0.1]}
    assert parameter_names(Outer) == ["seed", "push.force", "push.point"]


def test_unknown_keys_are_rejected_listing_valid_ones():
    with pytest.raises(ConfigError, match=r"unknown key\(s\) in \[push\]: frce; valid keys: force, point"):
        from_dict(Outer, {"push": {"frce": 1}})
    with pytest.raises(ConfigError, match=r"unknown parameter\(s\): push.frc; valid parameters: push.force"):
        override(Outer(), {"push.frc": 1})


def test_override_validates_through_the_dataclass():
    assert override(Outer(), {"push.force": 50}).push.force == 50.0
    with pytest.raises(ConfigError, match=r"push.force = 500.0 N is out of range; valid range is \[0, 100\] N"):
        override(Outer(), {"push.force": 500})
    with pytest.raises(ConfigError, match="push.point must have 3 entries"):
        from_dict(Outer, {"push": {"point": [1, 2]}})
