"""Unit conversion on the check path without pint.

pint costs ~0.3 s to import and more to build its registry, which would dominate the cold
start of `macoplanner check`. So when a device is compiled, every conversion it can need is
asked of pint once (`ir_schema.units`, the one unit semantics) and stored as an affine map
(scale, offset); the compiled model carries the table. A unit the table lacks (a plan that
writes `kHz` where the spec only says `Hz`) falls back to pint, lazily.
"""

from __future__ import annotations

from collections.abc import Iterable

# Units a plan or a device memory plausibly uses for a dimension the spec already has.
COMMON_UNITS: tuple[str, ...] = (
    "ms", "s", "min", "h", "Hz", "kHz", "rpm", "mW", "W", "kW", "degC", "degF", "K", "mm", "cm",
    "m", "V", "mV", "kV", "A", "mA", "%", "bar", "kPa", "psi", "N", "deg", "rad", "L", "l/min",
)

Affine = tuple[float, float]


class UnitTable:
    """(from_unit, to_unit) → (scale, offset); `None` is a plain number (no conversion)."""

    def __init__(self, table: dict[tuple[str, str], Affine] | None = None) -> None:
        self.table: dict[tuple[str, str], Affine] = dict(table or {})

    def affine(self, from_unit: str | None, to_unit: str | None) -> Affine:
        """Raise `ValueError` (pint's UnitError) for unknown units or other dimensions."""
        if from_unit is None or to_unit is None or from_unit == to_unit:
            return (1.0, 0.0)
        hit = self.table.get((from_unit, to_unit))
        if hit is not None:
            return hit
        from macoplanner.ir_schema import units

        zero = units.convert(0.0, from_unit, to_unit)
        one = units.convert(1.0, from_unit, to_unit)
        aff = (one - zero, zero)
        self.table[(from_unit, to_unit)] = aff
        return aff

    def convert(self, value: float, from_unit: str | None, to_unit: str | None) -> float:
        scale, offset = self.affine(from_unit, to_unit)
        return _tidy(scale * value + offset) if (scale, offset) != (1.0, 0.0) else value

    def convert_delta(self, value: float, from_unit: str | None, to_unit: str | None) -> float:
        """A difference (a tolerance): the offset of affine units does not apply."""
        scale = self.affine(from_unit, to_unit)[0]
        return _tidy(scale * value) if scale != 1.0 else value


def _tidy(x: float) -> float:
    """Drop the rounding noise of an affine conversion (86 degF is 30 degC, not
    29.99999999999895): 12 significant digits, far below any panel's resolution."""
    return float(f"{x:.12g}")


def build_table(spec_units: Iterable[str | None]) -> UnitTable:
    """Ask pint for every conversion between the spec's units and the common units of the
    same dimensions (compile time only)."""
    from macoplanner.ir_schema import units

    table = UnitTable()
    used = sorted({u for u in spec_units if u is not None and units.is_unit(u)})
    pool = sorted(set(used) | {u for u in COMMON_UNITS if units.is_unit(u)})
    for to_unit in used:
        for from_unit in pool:
            if from_unit != to_unit and units.same_dimension(from_unit, to_unit):
                table.affine(from_unit, to_unit)
                table.affine(to_unit, from_unit)
    return table
