"""Parse tree → IR for the expression part of the language: conditions, action patterns and
LTLf formulas, every node with the span of its source text.

The builder of whole spec files (`build.py`) extends this one; a lone condition or formula
(a plan's `verify`, the `ltl` verb) is built by this one alone, so it never loads the device
model of `ir_schema.model`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from lark import Token, v_args
from lark.visitors import Transformer_NonRecursive

from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import ltlf as L
from macoplanner.ir_schema.span import Span


@dataclass(frozen=True)
class At:
    """A value with the span it is written at, until its item records the span."""

    value: Any
    span: Span | None


class Spans:
    """Span helpers shared by the builders."""

    file: str

    def _span(self, meta: Any) -> Span | None:
        if getattr(meta, "empty", True):
            return None
        return Span(file=self.file, line=meta.line, column=meta.column,
                    end_line=meta.end_line, end_column=meta.end_column)

    def _tspan(self, tok: Token) -> Span:
        return Span(file=self.file, line=tok.line, column=tok.column,
                    end_line=tok.end_line, end_column=tok.end_column)

    def _kw(self, meta: Any, word: str) -> dict[str, Span]:
        """The span of the keyword `word` that opens the clause at `meta`."""
        return {f"kw.{word}": Span(file=self.file, line=meta.line, column=meta.column,
                                   end_line=meta.line, end_column=meta.column + len(word))}

    @staticmethod
    def _split(children: list[Any], cls: type) -> tuple[list[Any], Any]:
        """Separate a trailing provenance (or other marker) from a node's children."""
        if children and isinstance(children[-1], cls):
            return children[:-1], children[-1]
        return children, None

    def _named(self, tok: Token) -> dict[str, Span]:
        return {"name": self._tspan(tok)}

    def _listed(self, field: str, toks: list[Token]) -> dict[str, Span]:
        return {f"{field}.{i}": self._tspan(t) for i, t in enumerate(toks)}



class ExprBuild(Spans, Transformer_NonRecursive):
    """Bottom-up construction of expression and formula nodes; not recursive, so formulas nest
    as deep as the driver allows."""

    def __init__(self, file: str):
        super().__init__(visit_tokens=False)
        self.file = file

    # -- literals, operands, expressions
    @v_args(meta=True)
    def unit(self, meta, c):
        return At(str(c[0]), self._tspan(c[0]))

    @v_args(meta=True)
    def ref(self, meta, c):
        return X.Ref(name=str(c[0]), span=self._span(meta))

    @v_args(meta=True)
    def true(self, meta, c):
        return X.BoolLit(value=True, span=self._span(meta))

    @v_args(meta=True)
    def false(self, meta, c):
        return X.BoolLit(value=False, span=self._span(meta))

    @v_args(meta=True)
    def quantity(self, meta, c):
        return X.Quantity(value=float(c[0]), unit=c[1].value if len(c) > 1 else None,
                          span=self._span(meta))

    @v_args(meta=True)
    def comparison(self, meta, c):
        left, op, right = (self._operand(c[0]), str(c[1]), self._operand(c[2]))
        return X.Cmp(left=left, op=op, right=right, span=self._span(meta))

    def _operand(self, o):
        if isinstance(o, Token):  # PARAM_REF
            return X.ParamRef(name=str(o), span=self._tspan(o))
        return o

    @v_args(meta=True)
    def neg(self, meta, c):
        return X.Not(arg=c[0], span=self._span(meta))

    @v_args(meta=True)
    def conjunction(self, meta, c):
        args = [a for x in c for a in (x.args if isinstance(x, X.And) else (x,))]
        return X.And(args=tuple(args), span=self._span(meta))

    @v_args(meta=True)
    def disjunction(self, meta, c):
        args = [a for x in c for a in (x.args if isinstance(x, X.Or) else (x,))]
        return X.Or(args=tuple(args), span=self._span(meta))

    @v_args(meta=True)
    def implication(self, meta, c):
        return X.Implies(left=c[0], right=c[1], span=self._span(meta))

    # -- action patterns and primitives
    def prim_kw(self, c):
        return str(c[0])

    @v_args(meta=True)
    def target_name(self, meta, c):
        return X.TargetName(name=str(c[0]), span=self._span(meta))

    @v_args(meta=True)
    def target_any(self, meta, c):
        return X.TargetAny(span=self._span(meta))

    @v_args(meta=True)
    def target_kind(self, meta, c):
        return X.TargetKind(control_kind=str(c[0]), span=self._span(meta))

    @v_args(meta=True)
    def star(self, meta, c):
        return X.Wildcard(span=self._span(meta))

    @v_args(meta=True)
    def pattern(self, meta, c):
        value = c[2] if len(c) > 2 else None
        if isinstance(value, Token):
            value = X.Ref(name=str(value), span=self._tspan(value))
        return X.Pattern(primitive=c[0], target=c[1] if len(c) > 1 else None, value=value,
                         span=self._span(meta))

    # -- LTLf: the operators over the atoms of conditions
    def _lspan(self, meta) -> L.Span | None:
        return L.Span.of(self._span(meta))

    @v_args(meta=True)
    def ltl_atom(self, meta, c):
        return L.Atom.of(c[0], self._lspan(meta))

    @v_args(meta=True)
    def ltl_name(self, meta, c):
        return L.Atom.of(X.Ref(name=str(c[0]), span=self._span(meta)), self._lspan(meta))

    @v_args(meta=True)
    def ltl_group(self, meta, c):
        """The inner node, its span widened to the parentheses (what a caret should cover)."""
        node = dataclasses.replace(c[0], span=self._lspan(meta))
        hash(node)
        return node

    def __default__(self, data, children, meta):
        """The LTLf constants and operators: one node type per alias (`ltl_until` → Until)."""
        op = _OPERATORS.get(str(data))
        if op is None:
            return super().__default__(data, children, meta)
        node = op(*children, span=self._lspan(meta))
        hash(node)  # children first, so hashing a deep formula later never recurses deeply
        return node



_OPERATORS: dict[str, type] = {
    "ltl_top": L.Top, "ltl_bottom": L.Bottom,
    "ltl_not": L.Not, "ltl_next": L.Next, "ltl_weak_next": L.WeakNext,
    "ltl_eventually": L.Eventually, "ltl_always": L.Always, "ltl_yesterday": L.Yesterday,
    "ltl_once": L.Once, "ltl_historically": L.Historically, "ltl_until": L.Until,
    "ltl_release": L.Release, "ltl_weak_until": L.WeakUntil, "ltl_since": L.Since,
    "ltl_and": L.And, "ltl_or": L.Or, "ltl_implies": L.Implies, "ltl_iff": L.Iff,
}
