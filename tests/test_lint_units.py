"""`ir_schema.units`: quantities compare after conversion, unknown units are detected, and
pint is loaded only when a unit is first needed."""

from __future__ import annotations

import subprocess
import sys

import pytest

from macoplanner.ir_schema import units as U


def test_minutes_and_seconds_are_equal() -> None:
    assert U.convert(5, "min", "s") == pytest.approx(300)
    assert U.convert(300, "s", "min") == pytest.approx(5)
    assert U.same_dimension("min", "s")


def test_affine_units_and_deltas() -> None:
    assert U.convert(20, "degC", "K") == pytest.approx(293.15)
    assert U.convert(0.5, "degC", "K", delta=True) == pytest.approx(0.5)
    assert U.convert(212, "degF", "degC") == pytest.approx(100)


def test_rpm_is_one_cycle_per_minute() -> None:
    assert U.convert(1200, "rpm", "Hz") == pytest.approx(20)
    assert U.dimension("rpm") == U.dimension("Hz")


def test_dimensions() -> None:
    assert U.same_dimension("Hz", "rpm")
    assert not U.same_dimension("s", "mm")
    assert U.same_dimension("%", None)  # percent is dimensionless, like a plain number
    assert U.dimension("s") == "[time]"
    assert U.dimension(None) == "dimensionless"
    assert U.to_mm(2, "cm") == pytest.approx(20)
    assert U.to_mm(7, None) == 7


def test_unknown_units() -> None:
    assert U.is_unit("degC") and U.is_unit("%") and U.is_unit(None)
    assert not U.is_unit("degrees_c")
    assert not U.same_dimension("degrees_c", "degrees_c")
    with pytest.raises(U.UnitError, match="unknown unit 'furlongz'"):
        U.convert(1, "furlongz", "m")
    with pytest.raises(U.UnitError, match="different dimensions"):
        U.convert(1, "s", "mm")


def test_pint_is_imported_lazily() -> None:
    code = ("import sys; import macoplanner.ir_schema.units as U; "
            "assert 'pint' not in sys.modules; U.is_unit('s'); assert 'pint' in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
