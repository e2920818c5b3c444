"""Rules are typed in the IR: formulas are trees over typed atoms, built once by the parser.

Printing a rule's formula and parsing it back gives the same tree; every node and every name
has a span on its source text; and nothing after loading parses spec text again.
"""

from __future__ import annotations

from pathlib import Path

import lark
import pytest
from hypothesis import HealthCheck, given, settings

from macoplanner.compiler.lint.checks import static_checks
from macoplanner.compiler.semantics.compiled import compile_device
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.grammar.loader import load_spec
from macoplanner.grammar.ltlf import parse_formula
from macoplanner.grammar.parser import parse_condition, parse_source
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import ltlf, ltlf_json
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.compare import semantic_dump
from strategies import examples, spec_texts

ROOT = Path(__file__).resolve().parent.parent


def _rules(text: str) -> list[M.Rule]:
    pf = parse_source(text, "t.maco")
    assert not pf.diagnostics, pf.diagnostics
    return [i for b in pf.blocks for i in b.items if isinstance(i, M.Rule)]


def _typed(f: ltlf.Formula) -> object:
    """The tree with its typed atoms, spans excluded (`==` on formulas compares atom text)."""
    return semantic_dump(ltlf_json.to_node(f))


@given(spec_texts(comments=False))
@settings(max_examples=examples(60), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
def test_printed_formulas_parse_back_to_equal_trees(case: tuple[M.Spec, str]) -> None:
    _, text = case
    for r in _rules(text):
        again = parse_formula(ltlf.to_text(r.formula))
        assert again == r.formula
        assert _typed(again) == _typed(r.formula)
        assert all(e is not None for e in ltlf.atom_exprs(r.formula).values())


SPEC = """device d {
  control ON_BUTTON: button
  state load: enum {OFF, ON} = OFF
  state t: number degC
  rule r =  G( press(ON_BUTTON)  ->  (load == OFF &
     X !(t <  20 degC)) )  S  ready
  rule k: forbid toggle(LOAD_SWITCH, ON) when  load ==  OFF
}
"""


def _slice(text: str, line: int, column: int, end_line: int, end_column: int) -> str:
    lines = text.split("\n")
    if line == end_line:
        return lines[line - 1][column - 1:end_column - 1]
    return "\n".join([lines[line - 1][column - 1:], *lines[line:end_line - 1],
                      lines[end_line - 1][:end_column - 1]])


def _names(e: object) -> list[tuple[str, object]]:
    """(name, node) of every name inside a typed atom."""
    out: list[tuple[str, object]] = []
    if isinstance(e, X.Ref | X.TargetName):
        out.append((e.name, e))
    elif isinstance(e, X.TargetKind):
        out.append((f"any {e.control_kind}", e))
    if isinstance(e, X.Cmp):
        out += _names(e.left) + _names(e.right)
    if isinstance(e, X.Pattern):
        out += _names(e.target) + _names(e.value)
    return out


def test_every_node_and_name_of_a_rule_spans_its_source_text() -> None:
    raw, templated = _rules(SPEC)
    nodes = list(ltlf.subformulas(raw.formula))
    assert len(nodes) == 10
    for g in nodes:
        assert g.span is not None, g
        source = _slice(SPEC, *g.span)
        assert parse_formula(source) == g, (source, g)  # the text it spans says exactly it
        if isinstance(g, ltlf.Atom):
            assert g.expr is not None and g.expr.span is not None
            s = g.expr.span
            assert X.to_text(parse_condition(_slice(
                SPEC, s.line, s.column, s.end_line, s.end_column))) == g.text
            for name, node in _names(g.expr):
                n = node.span  # type: ignore[attr-defined]
                assert _slice(SPEC, n.line, n.column, n.end_line, n.end_column) == name
    # A template's formula: its arguments' nodes span the arguments, the rest the rule.
    rule = _slice(SPEC, templated.span.line, templated.span.column, templated.span.end_line,
                  templated.span.end_column)
    assert rule.startswith("rule k: forbid")
    for g in ltlf.subformulas(templated.formula):
        assert g.span is not None
        source = _slice(SPEC, *g.span)
        if isinstance(g, ltlf.Atom):
            assert " ".join(source.split()) == g.text
        else:
            assert source == rule or parse_formula(source) == g


def test_nothing_parses_spec_text_after_loading(monkeypatch: pytest.MonkeyPatch,
                                                tmp_path: Path) -> None:
    """Lint, check and PDDL export of the shipped specs read the IR only."""
    from macoplanner.checker.verify import check
    from macoplanner.cli.export import export
    from macoplanner.compiler.pddl import inputs

    result = load_spec([ROOT / "specs"])
    assert result.ok
    handle, resolved = inputs.load([str(ROOT / "specs")], str(ROOT / "examples" /
                                                              "generator_task.json"),
                                   use_cache=False)

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("spec text parsed again after loading")

    monkeypatch.setattr(lark.Lark, "parse", refuse)
    assert not [d for d in static_checks(result).diagnostics if d.severity == "error"]
    for device in result.spec.devices:
        linked = LinkedDevice(compile_device(device))
        check(linked, [], linked.cd.defaults)
    written = export(handle, resolved, "all", tmp_path, max_states=200)
    assert "(define (domain" in Path(written["domain"]).read_text(encoding="utf-8")
