"""The semantic checks of `lint` (E060, E061, W062, W063, E064, E065): each fires on its
fixture exactly where the fixture's caret says, and the shipped specs stay clean."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

from lint_support import expectations
from macoplanner.checker.verify import check
from macoplanner.cli import main
from macoplanner.compiler.lint.checks import static_checks
from macoplanner.compiler.lint.semantic import semantic_checks
from macoplanner.grammar.codes import CODES
from macoplanner.grammar.loader import LoadResult, load_spec
from macoplanner.ir_schema import model as M
from strategies import devices

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "tests" / "specs"
FIXTURES = sorted((SPECS / "semantic").glob("*.maco"))
SEMANTIC_CODES = {"E060", "E061", "W062", "W063", "E064", "E065"}


def lint(*paths: Path) -> list:
    result = load_spec(list(paths))
    assert result.ok, result.diagnostics
    return static_checks(result, audit=False).diagnostics + semantic_checks(result, verify=check)


def one(path: Path, code: str, line: int | None = None):
    found = [d for d in lint(path) if d.code == code and (line is None or d.line == line)]
    assert found, code
    return found[0]


# ------------------------------------------------------------------ fixtures


@pytest.mark.parametrize("path", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_fixture_fires_exactly_where_marked(path: Path) -> None:
    got = {(d.code, d.line, d.column) for d in lint(path)}
    assert got == expectations(path)


def test_every_semantic_code_has_a_fixture_and_an_explanation() -> None:
    fired = {code for p in FIXTURES for code, _, _ in expectations(p)}
    assert fired == SEMANTIC_CODES
    for code in SEMANTIC_CODES:
        assert code in CODES and CODES[code].explanation


def test_severities_follow_the_code_table() -> None:
    for path in FIXTURES:
        for d in lint(path):
            assert d.severity == CODES[d.code].severity


def test_fixture_folder_lints_as_one_spec() -> None:
    together = {(Path(d.file).name, d.code, d.line) for d in lint(SPECS / "semantic")}
    alone = {(p.name, c, ln) for p in FIXTURES for c, ln, _ in expectations(p)}
    assert together == alone


# ------------------------------------------------------------------ what the findings say


def test_unsatisfiable_rule_names_the_impossible_letter() -> None:
    path = SPECS / "semantic" / "e060_unsatisfiable_rule.maco"
    assert one(path, "E060", 10).help == (
        "a satisfying trace needs a position with {load == OFF, load == ON}, which no state "
        "and action of the device can produce together")
    assert "press(ON_BUTTON), toggle(LOAD_SWITCH, ON)" in one(path, "E060", 13).help
    assert one(path, "E060", 16).help == "no finite trace satisfies its formula"


def test_vacuous_rule_names_its_trigger() -> None:
    path = SPECS / "semantic" / "w062_vacuous_rule.maco"
    assert one(path, "W062", 12).message == (
        "rule hot_start is vacuous: its trigger `temp_c > 60 degC & press(ON_BUTTON)` can "
        "never hold")
    assert "every trace the device can produce satisfies it" in one(path, "W062", 20).message


def test_redundant_rule_names_a_minimal_set_of_implying_rules() -> None:
    path = SPECS / "semantic" / "w063_redundant_rule.maco"
    assert one(path, "W063", 14).message == (
        "rule no_stop_under_load is redundant: it is implied by load_off_before_stop")
    d = one(path, "W063", 19)
    assert d.message.endswith("implied by cold_load, running_load")
    assert len(d.related) == 2


def test_unsatisfiable_spec_names_the_conflicting_rules() -> None:
    d = one(SPECS / "semantic" / "e061_unsatisfiable_spec.maco", "E061")
    assert "must_start, stays_stopped" in d.help and "load_off" not in d.help


def test_overlapping_guards_come_with_a_witness_state() -> None:
    path = SPECS / "semantic" / "e064_overlapping_guards.maco"
    d = one(path, "E064", 16)
    assert d.help == "both hold when engine = STOPPED, temp_c = 10 degC"
    assert "press(ON_BUTTON) may lead to NO_LOAD or to WITH_LOAD" in d.message
    assert d.related[0].startswith("the other transition is at ")
    assert "toggle(LOAD_SWITCH, ON)" in one(path, "E064", 20).message


def test_rejected_procedure_cites_the_manual_and_the_rule() -> None:
    path = SPECS / "semantic" / "e065_procedure_rejected.maco"
    d = one(path, "E065", 15)
    assert "run from the state of test p1_cold" in d.message
    assert "no_cold_load at step 2" in d.message
    assert d.help == ("the plan the procedure gives: 1. press(ON_BUTTON); "
                      "2. toggle(LOAD_SWITCH, ON)")
    assert d.related[0].endswith("manual.md:9")  # the procedure's provenance
    assert "no_cold_load" in d.related[1] and d.related[1].endswith("manual.md:8")
    d = one(path, "E065", 22)  # no test: the precondition state, found by z3
    assert "from the default state with engine = RUNNING, load = ON" in d.message


# ------------------------------------------------------------------ clean specs


def test_shipped_specs_are_semantically_clean() -> None:
    """(Their lint time is printed by benchmarks/lint_bench.py.)"""
    result = load_spec([ROOT / "specs"])
    assert static_checks(result, audit=False).diagnostics == []
    assert semantic_checks(result, verify=check) == []


def test_example_is_semantically_clean() -> None:
    """The example spec showcases every construct and is consistent: its procedure passes,
    no rule is redundant, vacuous or unsatisfiable."""
    assert lint(SPECS / "example.maco") == []


def test_lint_cli_runs_the_semantic_layer(capsys: pytest.CaptureFixture[str]) -> None:
    path = str(SPECS / "semantic" / "e065_procedure_rejected.maco")
    assert main(["lint", "--no-audit", path]) == 1
    assert "error[E065]" in capsys.readouterr().out
    assert main(["lint", "--no-audit", "--no-semantic", path]) == 0
    assert main(["lint", str(ROOT / "specs")]) == 0


# ------------------------------------------------------------------ precondition states


def test_precondition_state_changes_as_little_as_possible() -> None:
    from macoplanner.compiler.lint.semantic_procedures import minimal_state
    from macoplanner.compiler.lint.semantic_z3 import StateSpace
    from macoplanner.compiler.semantics.compiled import compile_device
    from macoplanner.grammar.parser import parse_condition

    result = load_spec([SPECS / "semantic" / "e065_procedure_rejected.maco"])
    cd = compile_device(result.spec.devices[0])
    space = StateSpace(cd.symbols)
    names = [s.name for s in cd.symbols.slots]

    def changed(text: str) -> dict[str, object]:
        found = minimal_state(cd, space, parse_condition(text))
        assert found is not None
        return {names[i]: v for i, v in found[1].items()}

    assert changed("engine == STOPPED") == {}
    assert changed("engine == RUNNING & load == ON") == {"engine": "RUNNING", "load": "ON"}
    assert changed("temp_c < 5 degC | load == ON") == {"load": "ON"}  # first in order
    v = changed("temp_c > 30.5 degC & temp_c < 33 degC")["temp_c"]
    assert v in (31.0, 32.0)  # a whole number where one fits
    assert minimal_state(cd, space, parse_condition("temp_c > 60 degC")) is None


# ------------------------------------------------------------------ robustness


@settings(max_examples=300, deadline=None, database=None,
          suppress_health_check=list(HealthCheck))
@given(devices())
def test_random_devices_never_crash_the_semantic_layer(device: M.Device) -> None:
    """Random well-formed devices (inconsistent rules, odd FSMs and procedures included)
    give semantic findings, never exceptions."""
    result = LoadResult(M.Spec(devices=(device,)), [], {})
    for d in semantic_checks(result, verify=check):
        assert d.code in SEMANTIC_CODES and d.severity == CODES[d.code].severity
