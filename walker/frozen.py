"""Frozen dataclass instances built whole, for the results the control tick builds every 10 ms.

A frozen dataclass's ``__init__`` stores each field through its own ``object.__setattr__`` call (the frozen
guard's way round) and then runs ``__post_init__``; :func:`make` hands the instance its ``__dict__`` in one call,
the fields by name in field order, as ``__init__`` would leave them: the same object (equality, hash, repr,
pickling, the frozen ``__setattr__``) at about half the cost. :func:`frozen_result` marks and checks a class that
:func:`make` may build (no ``__post_init__`` it would skip, no slots); a class with a ``__post_init__`` may still be
built by :func:`make` where the caller has made its checks (``FootPose._finite``).
"""

from __future__ import annotations

from typing import Any, TypeVar

_T = TypeVar("_T")

_new, _set = object.__new__, object.__setattr__


def frozen_result(cls: type[_T]) -> type[_T]:
    """Check that ``cls`` is a frozen dataclass :func:`make` may build (one whose instances keep their fields in
    their ``__dict__`` and that has no ``__post_init__`` to run); returns it."""
    params = getattr(cls, "__dataclass_params__", None)
    if params is None or not params.frozen or hasattr(cls, "__post_init__") or hasattr(cls, "__slots__"):
        raise TypeError(f"{cls.__name__} is not a frozen dataclass without __post_init__ and slots")
    return cls


def make(cls: type[_T], fields: dict[str, Any]) -> _T:
    """The instance of frozen dataclass ``cls`` with ``fields`` (every field by name, in field order) that
    ``cls(**fields)`` builds, without its ``__init__`` (module docstring); ``fields`` becomes its ``__dict__``."""
    obj = _new(cls)
    _set(obj, "__dict__", fields)
    return obj
