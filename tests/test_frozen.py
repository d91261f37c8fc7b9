"""walker.frozen: a frozen dataclass built whole is the object its __init__ builds; classes it would
misbuild are refused."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import pytest

from walker.frozen import frozen_result, make


@frozen_result
@dataclasses.dataclass(frozen=True)
class _Point:
    x: float
    y: float = 0.0


def test_make_builds_what_init_builds():
    a, b = make(_Point, {"x": 1.0, "y": -0.0}), _Point(1.0, -0.0)
    assert a == b and hash(a) == hash(b) and repr(a) == repr(b)
    assert dataclasses.astuple(a) == (1.0, -0.0) and str(a.y) == "-0.0"
    assert pickle.loads(pickle.dumps(a)) == b and copy.deepcopy(a) == b
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.x = 2.0  # type: ignore[misc]


def test_classes_make_would_misbuild_are_refused():
    @dataclasses.dataclass
    class Mutable:
        x: float

    @dataclasses.dataclass(frozen=True)
    class Checked:
        x: float

        def __post_init__(self) -> None:
            pass

    @dataclasses.dataclass(frozen=True, slots=True)
    class Slotted:
        x: float

    class Plain:
        pass

    for cls in (Mutable, Checked, Slotted, Plain):
        with pytest.raises(TypeError, match=f"{cls.__name__} is not a frozen dataclass without __post_init__"):
            frozen_result(cls)
