"""LTLf concrete syntax (docs/spec-language.md): precedence, atoms, spans, errors, round trips."""

from __future__ import annotations

import pickle

import pytest
from hypothesis import given
from hypothesis import strategies as st

from macoplanner.grammar.ltlf import LtlfSyntaxError, parse_formula
from macoplanner.ir_schema import ltlf as ast
from macoplanner.ir_schema.ltlf import (
    Always,
    And,
    Atom,
    Bottom,
    Eventually,
    Historically,
    Iff,
    Implies,
    Next,
    Not,
    Once,
    Or,
    Release,
    Since,
    Span,
    Top,
    Until,
    WeakNext,
    WeakUntil,
    Yesterday,
    atoms,
    to_text,
)
from test_ltlf_strategies import formulas, rich_leaves

a, b, c = Atom("a"), Atom("b"), Atom("c")


@pytest.mark.parametrize(("text", "expected"), [
    ("true", Top()),
    ("false", Bottom()),
    ("a", a),
    ("!a", Not(a)),
    ("X a", Next(a)),
    ("WX a", WeakNext(a)),
    ("F a", Eventually(a)),
    ("G a", Always(a)),
    ("Y a", Yesterday(a)),
    ("O a", Once(a)),
    ("H a", Historically(a)),
    ("a U b", Until(a, b)),
    ("a R b", Release(a, b)),
    ("a W b", WeakUntil(a, b)),
    ("a S b", Since(a, b)),
    ("a & b", And(a, b)),
    ("a | b", Or(a, b)),
    ("a -> b", Implies(a, b)),
    ("a <-> b", Iff(a, b)),
    # precedence: unary > U R W S > & > | > -> > <->
    ("!a U b", Until(Not(a), b)),
    ("X a & b", And(Next(a), b)),
    ("a U b & c", And(Until(a, b), c)),
    ("a & b U c", And(a, Until(b, c))),
    ("a | b & c", Or(a, And(b, c))),
    ("a -> b | c", Implies(a, Or(b, c))),
    ("a <-> b -> c", Iff(a, Implies(b, c))),
    ("G a -> F b", Implies(Always(a), Eventually(b))),
    # associativity: U R W S and -> to the right; & | <-> to the left
    ("a U b U c", Until(a, Until(b, c))),
    ("a U b R c", Until(a, Release(b, c))),
    ("a S b W c", Since(a, WeakUntil(b, c))),
    ("a -> b -> c", Implies(a, Implies(b, c))),
    ("a & b & c", And(And(a, b), c)),
    ("a | b | c", Or(Or(a, b), c)),
    ("a <-> b <-> c", Iff(Iff(a, b), c)),
    ("(a U b) U c", Until(Until(a, b), c)),
    ("G F a", Always(Eventually(a))),
    ("!!a", Not(Not(a))),
    ("WX !a", WeakNext(Not(a))),
    ("a W X b", WeakUntil(a, Next(b))),
    # keywords inside identifiers are identifiers
    ("Xa", Atom("Xa")),
    ("WXa & Fb", And(Atom("WXa"), Atom("Fb"))),
    ("true_x", Atom("true_x")),
    ("Gate", Atom("Gate")),
])
def test_parse(text: str, expected: ast.Formula) -> None:
    assert parse_formula(text) == expected


@pytest.mark.parametrize(("text", "atom"), [
    ("press(OFF_BUTTON)", "press(OFF_BUTTON)"),
    ("toggle( DIRECTION ,REV )", "toggle(DIRECTION, REV)"),
    ("rotate(SPEED_KNOB, 20 Hz)", "rotate(SPEED_KNOB, 20 Hz)"),
    ("press(*)", "press(*)"),
    ("load==OFF", "load == OFF"),
    ("temp_c<20", "temp_c < 20"),
    ("unloaded_run_s >=  5 min", "unloaded_run_s >= 5 min"),
    ("x != -2.5", "x != -2.5"),
    ("x<-2", "x < -2"),
    ("voltage_ok == true", "voltage_ok == true"),
    ("300 s <= t", "300 s <= t"),
    ("x == 1.50", "x == 1.5"),
    ("press(any   button)", "press(any button)"),
])
def test_atoms_have_canonical_text(text: str, atom: str) -> None:
    assert parse_formula(text) == Atom(atom)


def test_comparison_binds_tighter_than_logic() -> None:
    f = parse_formula("G(press(OFF_BUTTON) -> load == OFF & !x == 1)")
    assert f == Always(Implies(Atom("press(OFF_BUTTON)"),
                               And(Atom("load == OFF"), Not(Atom("x == 1")))))
    assert atoms(f) == {"press(OFF_BUTTON)", "load == OFF", "x == 1"}


def test_spans_and_offsets() -> None:
    f = parse_formula("G(a -> X bb)")
    assert f.span == Span(1, 1, 1, 13)
    imp = f.a
    assert imp.span == Span(1, 2, 1, 13)
    assert imp.b.span == Span(1, 8, 1, 12)
    assert imp.b.a.span == Span(1, 10, 1, 12)
    g = parse_formula("G(a -> X bb)", line=7, column=20)
    assert g == f
    assert g.span == Span(7, 20, 7, 32)
    assert g.a.b.a.span == Span(7, 29, 7, 31)
    # later lines keep their own columns
    h = parse_formula("a &\n  b", line=3, column=5)
    assert h.b.span == Span(4, 3, 4, 4)


def test_spans_do_not_affect_equality_or_hash() -> None:
    x, y = Atom("p", span=Span(1, 1, 1, 2)), Atom("p", span=Span(9, 9, 9, 10))
    assert x == y and hash(x) == hash(y)
    assert {And(x, y): 1}[And(y, x)] == 1
    assert pickle.loads(pickle.dumps(Until(x, y))) == Until(x, y)


@pytest.mark.parametrize(("text", "col", "expected_word"), [
    ("", 1, "a name"),
    ("a &", 4, "a name"),
    ("(a", 3, "')'"),
    ("a )", 3, "end of formula"),
    ("a b", 3, "an operator"),
    ("x ==", 5, "a name"),
    ("press()", 7, "a name"),
    ("press(a,)", 9, "'*'"),
    ("f(a)", 2, "an operator"),
    ("5", 2, "a comparison operator"),
    ("a % b", 3, "an operator"),
    ("G", 2, "a unary operator"),
    ("a U", 4, "'('"),
])
def test_errors_point_at_the_problem(text: str, col: int, expected_word: str) -> None:
    with pytest.raises(LtlfSyntaxError) as info:
        parse_formula(text)
    e = info.value
    assert (e.line, e.column) == (1, col)
    assert e.end_column > e.column
    assert expected_word in e.expected
    assert e.help is not None and e.help.startswith("expected ")


def test_error_positions_follow_the_enclosing_file() -> None:
    with pytest.raises(LtlfSyntaxError) as info:
        parse_formula("a & (b | )", line=12, column=30)
    e = info.value
    assert (e.line, e.column, e.end_line, e.end_column) == (12, 39, 12, 40)
    assert e.message == "unexpected ')'"


def test_reserved_words_are_reserved_only_where_an_operator_may_stand() -> None:
    """One grammar with the spec: `gear == R` compares with an enum value `R`, as in a spec."""
    for kw in ("X", "WX", "F", "G", "U", "R", "W", "Y", "O", "H", "S"):
        assert parse_formula(f"load == {kw}") == Atom(f"load == {kw}")
        assert parse_formula(f"press({kw})") == Atom(f"press({kw})")
        if kw in ("U", "R", "W", "S"):  # no operand before it: a name
            assert parse_formula(kw) == Atom(kw)
        else:
            with pytest.raises(LtlfSyntaxError):
                parse_formula(kw)


def test_too_deep_is_a_syntax_error() -> None:
    with pytest.raises(LtlfSyntaxError, match="nested too deeply"):
        parse_formula("X " * 5000 + "a")
    assert ast.depth(parse_formula("X " * 300 + "a")) == 300


def test_grammar_is_loaded_once() -> None:
    """The LALR tables are built on first use and shared (parse speed: benchmarks/ltlf_bench.py)."""
    from macoplanner.grammar.parser import _lark

    parse_formula("a")
    built = _lark()
    for i in range(30):
        parse_formula(f"G(press(B{i}) -> load == OFF & X (a U b))")
    assert _lark() is built and _lark.cache_info().currsize == 1


@given(formulas(leaves=rich_leaves), st.integers(1, 50), st.integers(1, 80))
def test_to_text_round_trips(f: ast.Formula, line: int, column: int) -> None:
    text = to_text(f)
    g = parse_formula(text)
    assert g == f
    assert to_text(g) == text
    # an enclosing file's offset moves spans and nothing else
    h = parse_formula(text, line=line, column=column)
    assert h == f
    assert h.span is not None and (h.span.line, h.span.column) == (line, column)


_FORMULA_CHARS = "abXWFGURYOHS!&|-><=()*, 0123456789.truefalse_\n\t\"'#%é\x00"


@given(st.one_of(st.text(alphabet=_FORMULA_CHARS, max_size=40), st.text(max_size=40)))
def test_parser_raises_only_syntax_errors(text: str) -> None:
    try:
        f = parse_formula(text)
    except LtlfSyntaxError as e:
        assert e.line >= 1 and e.column >= 1
        assert (e.end_line, e.end_column) >= (e.line, e.column)
        assert isinstance(e.expected, list)
    else:
        assert parse_formula(to_text(f)) == f


def test_subformulas_post_order() -> None:
    f = parse_formula("a U (b & a)")
    subs = list(ast.subformulas(f))
    assert subs[-1] == f
    assert subs.index(Atom("a")) < subs.index(And(b, a))
    assert len(subs) == len(set(subs)) == 4


def test_spec_atom_shapes_parse() -> None:
    """Atoms the spec language writes: kind wildcards, percent units, quantities in calls."""

    f = parse_formula("G((press(any button) | rotate(K, 30 Hz)) -> x < 5 %)")
    assert atoms(f) == {"press(any button)", "rotate(K, 30 Hz)", "x < 5 %"}
    with pytest.raises(LtlfSyntaxError) as e:
        parse_formula("G(press(some button) -> a)")
    assert (e.value.line, e.value.column) == (1, 14)
