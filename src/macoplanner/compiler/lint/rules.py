"""Temporal rules: template arguments and raw LTLf formulas.

A template's arguments are conditions in which action patterns are atoms. A raw formula
(`rule ID = ...`) is parsed by the LTLf engine (E004 on a syntax error, at the error's position
in the spec); each of its atoms is parsed back as a spec condition so that its names resolve
like everywhere else. The LTLf package is imported only when a spec has a raw formula.
"""

from __future__ import annotations

import functools
from typing import Any

from macoplanner.compiler.lint.context import Lint
from macoplanner.compiler.lint.source import Where
from macoplanner.compiler.lint.types import Types
from macoplanner.grammar.diagnostics import Diagnostic, SpecError
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import model as M


def check_rules(lint: Lint, types: Types) -> None:
    for r in lint.device.rules:
        if r.template == "ltl":
            _formula(lint, types, r)
            continue
        for a in r.args:
            if isinstance(a, X.Pattern):
                types.pattern(a)
            else:
                types.condition(a, patterns=True)


def _ltlf() -> tuple[Any, type[Exception]] | None:
    try:
        from macoplanner.grammar.ltlf import LtlfSyntaxError, parse_formula
    except ImportError:
        return None
    return parse_formula, LtlfSyntaxError


def _formula(lint: Lint, types: Types, r: M.Rule) -> None:
    engine = _ltlf()
    if engine is None:
        return
    parse_formula, syntax_error = engine
    span = r.formula_span or r.span
    line, column = (span.line, span.column) if span else (1, 1)
    file = span.file if span else (lint.device.files[0] if lint.device.files else "<spec>")
    try:
        f = parse_formula(r.formula, line=line, column=column)
    except syntax_error as e:
        lint.report("E004", Where(file, e.line, e.column, e.end_line, e.end_column),
                    f"bad LTLf formula in rule {r.name}: {e.message}", getattr(e, "help", None))
        return
    except Exception as e:  # the engine promises one exception type; never crash lint
        lint.report("E004", span, f"the LTLf formula of rule {r.name} cannot be parsed "
                    f"({type(e).__name__}: {e})")
        return
    fallback = lint.where_of(span)
    for text, a in _atoms(f):
        where = Where(file, a.line, a.column, a.end_line, a.end_column) if a else fallback
        _atom(lint, types, text, where)


def _atoms(f: Any) -> list[tuple[str, Any]]:
    """Every atom occurrence (text, span) in source order, iteratively."""
    out: list[tuple[str, Any]] = []
    stack = [f]
    while stack:
        g = stack.pop()
        text = getattr(g, "text", None)
        if isinstance(text, str):
            out.append((text, getattr(g, "span", None)))
        stack.extend(reversed(getattr(g, "children", ())))
    return out


@functools.lru_cache(maxsize=4096)
def _parse_atom(text: str) -> X.Expr | str:
    """An atom as a spec condition (positions relative to the atom), or why it is not one.
    Cached: specs repeat atoms (`engine == RUNNING`) across many rules."""
    from macoplanner.grammar.parser import parse_condition

    try:
        return parse_condition(text, file="<atom>")
    except SpecError as e:
        return e.diagnostics[0].message if e.diagnostics else "not a condition"


def _atom(lint: Lint, types: Types, text: str, where: Where) -> None:
    """Resolve the names of one atom by parsing it as a spec condition."""
    cond = _parse_atom(text)
    if isinstance(cond, str):
        lint.report("E004", where, f"the atom '{text}' is not a condition or action pattern",
                    f"{cond}; atoms are comparisons (load == OFF), boolean variables, modes "
                    "and action patterns (press(C), toggle(C, V), rotate(C, *), move_to(C), "
                    "wait)")
        return
    # Exact positions inside the atom when it is written in canonical form, else the atom.
    exact = where.line == where.end_line and _source_slice(lint, where) == text
    before = len(lint.diagnostics)
    types.condition(cond, patterns=True)
    lint.diagnostics[before:] = [_relocate(d, where, exact) for d in lint.diagnostics[before:]]


def _source_slice(lint: Lint, w: Where) -> str | None:
    src = lint.sources.get(w.file)
    if src is None:
        return None
    return src.text[src.offset(w.line, w.column):src.offset(w.end_line, w.end_column)]


def _relocate(d: Diagnostic, where: Where, exact: bool) -> Diagnostic:
    """Move a diagnostic found in a re-parsed atom (line 1, column c) into the spec file."""
    if exact and d.line == 1 and d.end_line == 1:
        return Diagnostic(where.file, where.line, where.column + d.column - 1, where.line,
                          where.column + d.end_column - 1, d.severity, d.code, d.message,
                          d.help, d.related)
    return Diagnostic(where.file, where.line, where.column, where.end_line, where.end_column,
                      d.severity, d.code, d.message, d.help, d.related)
