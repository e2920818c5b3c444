"""Lowering conditions: names, namespaces, types, units — one semantics, two evaluators."""

from __future__ import annotations

from pathlib import Path

import pytest

from checker_support import compile_text, compiled
from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.values import UNKNOWN
from macoplanner.grammar.parser import parse_condition


def lower(device: str, text: str) -> C.LCond:
    cd = compiled(device)
    return C.Lowerer(cd.symbols, cd.units).lower(parse_condition(text))


def state(device: str, **values: object) -> list[object]:
    cd = compiled(device)
    s = list(cd.defaults)
    for k, v in values.items():
        s[cd.symbols.slot_index[k]] = v
    return s


def holds(device: str, text: str, **values: object) -> bool | None:
    c = lower(device, text)
    s = state(device, **values)
    v = C.eval3(c, s)
    if UNKNOWN not in s:
        assert C.compile_function(c)(s, C.NO_ACTION) == v
    return v


def test_value_and_mode_namespaces_coexist() -> None:
    # engine fixture: mode STOPPED and value STOPPED of `engine`
    assert holds("engine", "engine == STOPPED", engine="STOPPED", murphy_trip=True)
    assert not holds("engine", "STOPPED", engine="STOPPED", murphy_trip=True)  # the mode
    assert holds("engine", "STOPPED == engine", engine="STOPPED")
    assert holds("engine", "STOPPED == true", engine="STOPPED")


def test_units_convert_before_comparing() -> None:
    assert holds("engine", "temp_c < 68 degF", temp_c=19.0)
    assert not holds("engine", "temp_c < 68 degF", temp_c=20.0)
    assert holds("engine", "temp_c >= 293.15 K", temp_c=20.0)
    assert holds("generator", "unloaded_run_s >= 5 min", unloaded_run_s=300.0)
    assert holds("generator", "unloaded_run_s >= cooldown", unloaded_run_s=300.0)  # nominal
    assert holds("generator", "unloaded_run_s < 5", unloaded_run_s=4.0)  # plain: its unit


def test_leds_displays_and_controls() -> None:
    assert holds("generator", "LED_ON == OFF", engine="STOPPED")
    assert holds("generator", "LED_ON != OFF", engine="RUNNING")
    assert holds("generator", "LED_AC_OK", voltage_ok=True)
    assert holds("generator", "LOAD_SWITCH == ON", load="ON")
    assert holds("engine", "TEMP_DISPLAY < 20 degC", temp_c=10.0)
    assert holds("generator", "FUEL_VALVE == OPEN")


def test_kleene_logic_on_unknown_values() -> None:
    assert holds("generator", "engine == STOPPED | load == ON", engine="STOPPED",
                 load=UNKNOWN) is True
    assert holds("generator", "engine == RUNNING & load == ON", engine="STOPPED",
                 load=UNKNOWN) is False
    assert holds("generator", "engine == RUNNING & load == ON", engine="RUNNING",
                 load=UNKNOWN) is None
    assert holds("generator", "!(load == ON)", load=UNKNOWN) is None
    assert holds("generator", "load == ON -> engine == RUNNING", load="OFF",
                 engine=UNKNOWN) is True


@pytest.mark.parametrize(("text", "code"), [
    ("lod == ON", "E010"),
    ("load == MAYBE", "E012"),
    ("load < ON", "E013"),
    ("voltage_ok == ON", "E013"),
    ("unloaded_run_s > 5 mm", "E014"),
    ("LED_ON == 1", "E013"),  # an LED is an enum over OFF and ON: a number is no value
    ("load", "E013"),
    ("$value == ON", "E013"),
])
def test_lowering_errors(text: str, code: str) -> None:
    with pytest.raises(C.LowerError) as e:
        lower("generator", text)
    assert e.value.code == code


def test_did_you_mean() -> None:
    with pytest.raises(C.LowerError) as e:
        lower("generator", "lood == ON")
    assert e.value.help == "did you mean 'load'?"


def test_constant_folding() -> None:
    assert lower("generator", "5 min == 300 s") == C.TRUE
    assert lower("generator", "true & !false") == C.TRUE
    assert C.disj([C.FALSE, ("truth", 1)]) == ("truth", 1)


def test_python_source_is_plain(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, """
device toy {
  state t: number degC [-40, 150] = 20 degC
  state b: bool
  control LED: led { lit when t > 30 degC & !b }
}
""")
    c = C.Lowerer(cd.symbols, cd.units).lower(parse_condition("LED == ON | t <= 86 degF"))
    assert C.python_source(c) == "(((s[0] > 30.0) and (not (s[1] is True))) or (s[0] <= 30.0))"


def test_modes_referring_to_modes_and_cycles(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, """
device toy {
  state a: enum {P, Q} = P
  state b: bool
  mode M1 = a == P
  mode M2 = M1 & b
}
""")
    assert cd.symbols.modes["M2"] == ("and", (("cmp", "==", ("slot", 0, None), ("const", "P")),
                                              ("truth", 1)))
    from macoplanner.compiler.semantics.compiled import CompileError

    with pytest.raises(CompileError, match="defined in terms of itself"):
        compile_text(tmp_path, """
device toy {
  state a: enum {P, Q} = P
  mode M1 = a == P & M2
  mode M2 = M1
}
""")
