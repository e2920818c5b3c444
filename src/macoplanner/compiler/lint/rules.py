"""Temporal rules: template arguments and the atoms of raw LTLf formulas.

A template's arguments are conditions in which action patterns are atoms. A raw formula
(`rule ID = ...`) was parsed with the spec (a syntax error there is E004 at load time); its
atoms are typed conditions and patterns with their own spans, so their names resolve like
everywhere else and diagnostics point into the formula as written.
"""

from __future__ import annotations

from macoplanner.compiler.lint.context import Lint
from macoplanner.compiler.lint.types import Types
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import ltlf


def check_rules(lint: Lint, types: Types) -> None:
    for r in lint.device.rules:
        args = r.args if r.template != "ltl" else _atoms(r.formula)
        for a in args:
            if isinstance(a, X.Pattern):
                types.pattern(a)
            else:
                types.condition(a, patterns=True)


def _atoms(f: ltlf.Formula) -> list[X.Expr]:
    """Every typed atom occurrence, in source order (iteratively: formulas may nest deeply)."""
    out: list[X.Expr] = []
    stack = [f]
    while stack:
        g = stack.pop()
        if isinstance(g, ltlf.Atom) and g.expr is not None:
            out.append(g.expr)
        stack.extend(reversed(g.children))
    return out
