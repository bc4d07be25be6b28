"""Validation at the boundary of every model: one ParameterError naming the field, and the
checks the parameter dataclasses and the models' constructors share."""

from __future__ import annotations

import math


class ParameterError(ValueError):
    """A parameter outside its valid range; `field` names it, the message says what was expected."""

    def __init__(self, field_name: str, expected: str, got: object) -> None:
        self.field = field_name
        self.expected = expected
        self.got = got
        super().__init__(f"{field_name}: expected {expected}, got {got!r}")


def require(condition: bool, field_name: str, expected: str, got: object) -> None:
    if not condition:
        raise ParameterError(field_name, expected, got)


def finite(value: float) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def positive(name: str, value: float) -> None:
    require(finite(value) and value > 0, name, "a positive finite number", value)


def non_negative(name: str, value: float) -> None:
    require(finite(value) and value >= 0, name, "a non-negative finite number", value)


def pair(name: str, value: object) -> tuple[float, float]:
    ok = isinstance(value, tuple | list) and len(value) == 2 and all(finite(v) for v in value)
    require(ok, name, "a pair of two finite numbers [side 1, side 2]", value)
    assert isinstance(value, tuple | list)
    return (float(value[0]), float(value[1]))
