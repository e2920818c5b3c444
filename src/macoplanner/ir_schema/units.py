"""Units of the spec language (`300 s`, `5 min`, `20 degC`, `30 Hz`, `%`), backed by pint.

Quantities compare after conversion, so `5 min` and `300 s` are equal. pint takes ~0.3 s to
import and its registry is costly to build, so both happen on first use only (verbs that never
meet a unit never pay for them), and every answer is cached: a spec uses a handful of units
thousands of times.
"""

from __future__ import annotations

import functools
from typing import Any

# Spelling in specs → pint name. `%` is not a pint identifier; `deg` is pint's degree of arc.
# pint's `rpm` is 2π rad/min, so 60 rpm would be 6.28 Hz; on a panel a revolution is one cycle
# (a 60 rpm shaft turns at 1 Hz), so rpm is read as 1/min.
_ALIASES = {"%": "percent", "rpm": "1 / minute"}

_REGISTRY: Any = None


class UnitError(ValueError):
    """An unknown unit, or a conversion between different dimensions."""


def registry() -> Any:
    """The process-wide pint UnitRegistry, created on first use."""
    global _REGISTRY
    if _REGISTRY is None:
        import pint

        try:  # the on-disk cache makes later starts ~10x faster; it is optional
            _REGISTRY = pint.UnitRegistry(cache_folder=":auto:")
        except Exception:
            _REGISTRY = pint.UnitRegistry()
    return _REGISTRY


def _pint_name(unit: str | None) -> str:
    if unit is None:
        return "dimensionless"
    return _ALIASES.get(unit, unit)


@functools.lru_cache(maxsize=512)
def _units(unit: str | None) -> Any:
    name = _pint_name(unit)
    try:
        return registry().parse_units(name)
    except Exception as e:  # pint raises several error types (undefined, syntax, ...)
        raise UnitError(f"unknown unit '{unit}'") from e


def is_unit(unit: str | None) -> bool:
    """Whether `unit` names a unit pint knows (None means a plain number)."""
    try:
        _units(unit)
    except UnitError:
        return False
    return True


@functools.lru_cache(maxsize=1024)
def dimension(unit: str | None) -> str:
    """Dimension as text, e.g. `[time]`, `1 / [time]`, `dimensionless`; UnitError if unknown."""
    dim = _units(unit).dimensionality
    return str(dim) if dim else "dimensionless"


@functools.lru_cache(maxsize=1024)
def same_dimension(a: str | None, b: str | None) -> bool:
    """Whether quantities in `a` and `b` can be compared (`min` and `s`: yes; `s`, `mm`: no).

    An unknown unit is never of the same dimension as anything.
    """
    if a == b:
        return is_unit(a)
    try:
        return _units(a).dimensionality == _units(b).dimensionality
    except UnitError:
        return False


@functools.lru_cache(maxsize=1024)
def _affine(from_unit: str | None, to_unit: str | None) -> tuple[float, float]:
    """(scale, offset) with value_in_to = scale * value_in_from + offset."""
    _units(from_unit), _units(to_unit)  # UnitError for an unknown unit
    if _pint_name(from_unit) == _pint_name(to_unit):
        return 1.0, 0.0
    if not same_dimension(from_unit, to_unit):
        raise UnitError(f"cannot convert {from_unit or 'a plain number'} to "
                        f"{to_unit or 'a plain number'}: different dimensions")
    reg = registry()
    q = reg.Quantity
    zero = q(0.0, _pint_name(from_unit)).to(_pint_name(to_unit)).magnitude
    one = q(1.0, _pint_name(from_unit)).to(_pint_name(to_unit)).magnitude
    return float(one - zero), float(zero)


def convert(value: float, from_unit: str | None, to_unit: str | None, *,
            delta: bool = False) -> float:
    """`value` in `from_unit` expressed in `to_unit`; `delta=True` converts a difference
    (a tolerance), which ignores the offset of affine units (degC → K)."""
    scale, offset = _affine(from_unit, to_unit)
    return scale * value + (0.0 if delta else offset)


def to_mm(value: float, unit: str | None) -> float:
    """A panel length in millimetres; a plain number is taken to be in millimetres already."""
    return value if unit is None else convert(value, unit, "mm")
