"""Values of the symbolic state: enum values are `str`, booleans `bool`, numbers `float` in
their variable's unit, and `UNKNOWN` marks a value Abs() could not trust.

The state is a list indexed by slot; states are never mutated once built, so steps that change
nothing share the previous state object (cheap, and lets later passes skip unchanged states).
"""

from __future__ import annotations

from typing import Any


class _Unknown:
    """The single unknown value. Deliberately not falsy: code must test `is UNKNOWN`."""

    __slots__ = ()
    _instance: _Unknown | None = None

    def __new__(cls) -> _Unknown:
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return "UNKNOWN"

    def __reduce__(self) -> tuple[Any, ...]:
        return (_Unknown, ())


UNKNOWN: Any = _Unknown()

State = list[Any]


def fmt_number(value: float) -> str:
    """`300`, `2.5`, `-40`: the shortest text that reads back to the same number."""
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    return repr(float(value))


def value_text(value: Any, unit: str | None = None) -> str:
    """A value as the spec language writes it: `RUNNING`, `true`, `300 s`, `unknown`."""
    if value is UNKNOWN:
        return "unknown"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return fmt_number(value) + (f" {unit}" if unit else "")
    return str(value)


def json_value(value: Any) -> str | float | int | bool | None:
    """A value for JSON reports: integral numbers as ints, unknown as null."""
    if value is UNKNOWN:
        return None
    if isinstance(value, float) and value == int(value) and abs(value) < 1e15:
        return int(value)
    return value
