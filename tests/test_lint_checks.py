"""Each static check fires on its fixture, exactly where the fixture's caret says, and nowhere
else; the clean example and the clean fixture give no diagnostic at all."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from lint_support import expectations
from macoplanner.compiler.lint.checks import static_checks
from macoplanner.grammar.codes import CODES
from macoplanner.grammar.loader import load_spec

SPECS = Path(__file__).parent / "specs"
FIXTURES = sorted((SPECS / "lint").glob("*.maco"))

# Codes the static checks own; each needs a fixture that fires it.
STATIC_CODES = {"E002", "E010", "E011", "E012", "E013", "E014", "E015", "E016", "E017",
                "E018", "E019", "E020", "E021", "E022", "E023", "E024", "E030", "E031", "W040",
                "E041", "E042", "E043", "E050"}


def lint(path: Path) -> list:
    result = load_spec([path])
    assert result.ok, result.diagnostics
    return static_checks(result, audit=False).diagnostics  # fixtures: their manuals unaudited


@pytest.mark.parametrize("path", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_fixture_fires_exactly_where_marked(path: Path) -> None:
    got = {(d.code, d.line, d.column) for d in lint(path)}
    assert got == expectations(path)


def test_a_formula_that_does_not_parse_is_e004_where_marked() -> None:
    """Rule formulas are parsed with the spec: a syntax error inside one is E004 at load."""
    path = SPECS / "syntax" / "e004_ltlf_syntax.maco"
    result = load_spec([path])
    assert not result.ok
    assert {(d.code, d.line, d.column) for d in result.diagnostics} == expectations(path)
    assert all(d.help and d.help.startswith("expected ") for d in result.diagnostics)


def test_every_static_code_has_a_fixture_and_an_explanation() -> None:
    fired = {code for p in FIXTURES for code, _, _ in expectations(p)}
    assert fired >= STATIC_CODES
    for code in STATIC_CODES:
        assert code in CODES and CODES[code].explanation


def test_severities_follow_the_code_table() -> None:
    for path in FIXTURES:
        for d in lint(path):
            assert d.severity == CODES[d.code].severity


def test_example_is_clean() -> None:
    assert lint(SPECS / "example.maco") == []


def test_fixture_folder_lints_as_one_spec() -> None:
    """Unique device names: the folder loads as one spec, and yields the union of findings."""
    result = load_spec([SPECS / "lint"])
    assert result.ok
    assert {d.name for d in result.spec.devices} >= {"lint_clean", "lint_e010a"}
    together = {(Path(d.file).name, d.code, d.line) for d in static_checks(result, audit=False).diagnostics}
    alone = {(p.name, c, ln) for p in FIXTURES for c, ln, _ in expectations(p)}
    assert together == alone


# ------------------------------------------------------------------ help texts


def _one(path: Path, code: str):
    (d,) = [d for d in lint(path) if d.code == code][:1]
    return d


def test_did_you_mean_for_a_misspelled_control() -> None:
    d = _one(SPECS / "lint" / "e010_undefined_control.maco", "E010")
    assert d.message == "undefined control 'ON_BUTON'"
    assert d.help == "did you mean 'ON_BUTTON'?"


def test_did_you_mean_uses_names_of_the_right_kind() -> None:
    diags = lint(SPECS / "lint" / "e010_undefined_name.maco")
    helps = {d.message: d.help for d in diags}
    assert helps["undefined name 'lod'"] == "did you mean 'load'?"
    assert helps["undefined name 'laod'"] == "did you mean 'load'?"
    assert helps["'load_frist' is not a rule, safety clause, fsm, procedure or parameter"] == (
        "did you mean 'load_first'?")


def test_quote_help_points_at_the_right_line() -> None:
    d = _one(SPECS / "lint" / "e042_quote_not_found.maco", "E042")
    assert d.help == "the quote is at line 6: cite @m:6"


def test_overlap_witness_is_a_concrete_state() -> None:
    d = _one(SPECS / "lint" / "e021_overlapping_numeric.maco", "E021")
    assert d.help == "both hold when temp_c = 15 degC"
    d = _one(SPECS / "lint" / "e021_overlapping_modes.maco", "E021")
    assert d.help == "both hold when engine = RUNNING, load = ON"


def test_z3_witness_for_mixed_constraints() -> None:
    d = _one(SPECS / "lint" / "e022_uncovered_z3.maco", "E022")
    m = re.fullmatch(r"for example speed_hz = (\S+) Hz, target_hz = (\S+) Hz", d.help or "")
    assert m and m.group(1) == m.group(2)


def test_names_resolve_across_included_files(tmp_path: Path) -> None:
    """A device spread over files (include, or blocks in a folder) is checked as one."""
    (tmp_path / "m.md").write_text("The load is off or on.\n")
    (tmp_path / "main.maco").write_text(
        'device d {\n  manual m "m.md"\n  include "more.maco"\n'
        "  state load: enum {OFF, ON} = OFF @m:1\n}\n")
    (tmp_path / "more.maco").write_text(
        "device d {\n  control LOAD_SWITCH: switch {OFF, ON} { bind load } @m:1\n"
        "  mode LOADED = LOAD_SWITCH == ON & lood == ON @m:1\n}\n")
    result = load_spec([tmp_path / "main.maco"])
    assert result.ok
    (d,) = static_checks(result, audit=False).diagnostics
    assert (Path(d.file).name, d.code, d.line, d.column) == ("more.maco", "E010", 3, 37)
    assert d.help == "did you mean 'load'?"
