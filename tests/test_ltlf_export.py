"""DOT / JSON / HOA exports: guards are exact, readable and re-parseable."""

from __future__ import annotations

import json
import re

from hypothesis import given
from hypothesis import strategies as st

from macoplanner.compiler.ltlf import export
from macoplanner.compiler.ltlf.dfa import compile_dfa
from macoplanner.compiler.ltlf.reference import holds
from macoplanner.grammar.ltlf import parse_formula
from macoplanner.ir_schema.ltlf import Formula
from test_ltlf_strategies import formulas, letters


# builds guard BDDs, ISOP covers and re-parses every guard: a tenth of the profile's examples
@given(formulas(max_depth=4), letters())
def test_json_guards_reparse_and_select_the_right_successor(f: Formula, letter) -> None:
    d = compile_dfa(f)
    doc = json.loads(export.to_json(d))
    assert doc["states"] == d.num_states and doc["initial"] == d.initial
    assert set(doc["accepting"]) == set(d.accepting)
    for s in range(d.num_states):
        outs = [t for t in doc["transitions"] if t["from"] == s]
        chosen = [t["to"] for t in outs if holds(parse_formula(t["guard"]), [letter])]
        assert chosen == [d.step(s, letter)]  # guards partition the letters


def test_dot_is_readable_and_escaped() -> None:
    d = compile_dfa("G(press(OFF_BUTTON) -> load == OFF)")
    dot = export.to_dot(d)
    assert dot.startswith('digraph "DFA" {')
    assert '[label="press(OFF_BUTTON) & !load == OFF"]' in dot
    assert "__start -> 0;" in dot
    assert "doublecircle" in dot
    from macoplanner.ir_schema.ltlf import Atom

    q = compile_dfa(Atom('say("hi")\\n'))
    assert '\\"hi\\"' in export.to_dot(q)


def test_guard_text_does_not_depend_on_what_was_translated_before() -> None:
    """Atoms get their BDD levels in the order a process first sees them; the text must not."""
    compile_dfa("F(exp_load_b & X exp_press_a)")  # ranks exp_load_b before exp_press_a
    d = compile_dfa("G(exp_press_a -> exp_load_b)")
    assert '[label="exp_press_a & !exp_load_b"]' in export.to_dot(d)
    assert {t["guard"] for t in export.to_dict(d)["transitions"]} == {
        "exp_press_a & !exp_load_b", "!exp_press_a | exp_load_b", "true"}
    assert 'AP: 2 "exp_press_a" "exp_load_b"' in export.to_hoa(d)
    assert export.guard_text(d.guard(d.initial, d.step(d.initial, {"exp_press_a"}))) == (
        "!exp_load_b & exp_press_a")  # no order given: by text


def test_hoa_header_and_body() -> None:
    d = compile_dfa("G(a -> X b)")
    hoa = export.to_hoa(d)
    lines = hoa.splitlines()
    assert lines[0] == "HOA: v1"
    assert f"States: {d.num_states}" in lines
    assert f"Start: {d.initial}" in lines
    assert 'AP: 2 "a" "b"' in lines
    assert "acc-name: Buchi" in lines and "Acceptance: 1 Inf(0)" in lines
    assert lines[-1] == "--END--"
    marked = {int(m[1]) for m in re.finditer(r"^State: (\d+) \{0\}$", hoa, re.M)}
    assert marked == set(d.accepting)
    assert "[t] 2" in hoa  # the sink


@given(st.sampled_from(["a & b | !a & !b", "a | b | c", "!(a & b & c)", "a", "true", "false",
                        "a & !b | b & !c | c & !a"]))
def test_isop_covers_exactly(text: str) -> None:
    from macoplanner.compiler.ltlf import bdd_backend
    from macoplanner.compiler.ltlf.letters import rank

    f = parse_formula(text)
    b = bdd_backend.guard_manager()
    for a in "abc":
        rank(a)

    def to_bdd(g):
        from macoplanner.ir_schema import ltlf as ast

        match g:
            case ast.Top():
                return b.true
            case ast.Bottom():
                return b.false
            case ast.Atom(text=t):
                return bdd_backend.guard_var(t)
            case ast.Not(a=x):
                return ~to_bdd(x)
            case ast.And(a=x, b=y):
                return to_bdd(x) & to_bdd(y)
            case ast.Or(a=x, b=y):
                return to_bdd(x) | to_bdd(y)
        raise AssertionError(g)

    u = to_bdd(f)
    back = parse_formula(export.guard_text(u))
    assert to_bdd(back) == u
