"""Every row of the operator table in `macoplanner.compiler.ltlf`'s docstring is true, for the
reference evaluator and for the DFA alike."""

from __future__ import annotations

import itertools
import re

import pytest

import macoplanner.compiler.ltlf as ltlf
from macoplanner.compiler.ltlf.dfa import compile_dfa, equivalent
from macoplanner.compiler.ltlf.reference import holds
from macoplanner.grammar.ltlf import parse_formula
from macoplanner.ir_schema.ltlf import And, Bottom, Eventually, Formula, WeakNext

LAST = WeakNext(Bottom())
LETTERS = [frozenset(s) for r in range(3) for s in itertools.combinations(("a", "b"), r)]
TRACES = [list(t) for n in range(1, 5) for t in itertools.product(LETTERS, repeat=n)]


def _rows() -> list[tuple[str, str, str, str]]:
    doc = ltlf.__doc__ or ""
    rows = []
    for line in doc.splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        if len(cells) != 5 or not cells[0].startswith("`"):
            continue
        formula, _meaning, last, first, one = (c.replace("\\|", "|") for c in cells)
        rows.append((formula.strip("`"), last.strip("`"), first.strip("`"), one.strip("`")))
    return rows


ROWS = _rows()


def test_the_table_is_there() -> None:
    ops = {r[0] for r in ROWS}
    assert {"X a", "WX a", "F a", "G a", "a U b", "a R b", "a W b", "Y a", "O a", "H a",
            "a S b"} <= ops


def _at_last(f: Formula) -> Formula:
    return Eventually(And(LAST, f))


@pytest.mark.parametrize(("formula", "last", "first", "one"), ROWS, ids=[r[0] for r in ROWS])
def test_row(formula: str, last: str, first: str, one: str) -> None:
    f = parse_formula(formula)
    d = compile_dfa(f)
    if last != "—":
        g = parse_formula(last)
        for t in TRACES:
            assert holds(f, t, len(t) - 1) == holds(g, t, len(t) - 1)
        assert equivalent(compile_dfa(_at_last(f)), compile_dfa(_at_last(g)))
    if first != "—":
        g = parse_formula(first)
        for t in TRACES:
            assert holds(f, t, 0) == holds(g, t, 0)
        assert equivalent(d, compile_dfa(g))
    g = parse_formula(one)
    dg = compile_dfa(g)
    for letter in LETTERS:
        assert holds(f, [letter]) == holds(g, [letter])
        assert d.accepts([letter]) == dg.accepts([letter]) == holds(f, [letter])
