"""The JSON form of an LTLf formula: a tree of `FormulaNode`s, each atom with its typed
condition. Kept apart from `ir_schema.ltlf` so that the LTLf engine, which needs only the
tree, never imports pydantic; `Formula`'s pydantic hook imports this module when a model that
holds a formula is built."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema.ltlf import (
    BINARY_TYPES,
    UNARY_TYPES,
    Atom,
    Bottom,
    Formula,
    Span,
    Top,
)

Op = Literal["true", "false", "atom", "!", "X", "WX", "F", "G", "Y", "O", "H", "U", "R", "W",
             "S", "&", "|", "->", "<->"]
_BY_SYMBOL: dict[str, type] = {c.symbol: c for c in (Top, Bottom, *UNARY_TYPES, *BINARY_TYPES)}


class FormulaNode(BaseModel):
    """One LTLf node in JSON: its operator, its operands, and for an atom the typed atom."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    op: Op
    args: tuple[FormulaNode, ...] = ()
    text: str | None = Field(default=None, description="an atom's canonical text")
    atom: Annotated[X.Cmp | X.Ref | X.Pattern, Field(discriminator="kind")] | None = None
    span: tuple[int, int, int, int] | None = None


def to_node(f: Formula) -> FormulaNode:
    span = tuple(f.span) if f.span is not None else None  # type: ignore[attr-defined]
    if isinstance(f, Atom):
        return FormulaNode(op="atom", text=f.text, atom=f.expr, span=span)  # type: ignore[arg-type]
    return FormulaNode(op=f.symbol, args=tuple(to_node(c) for c in f.children),  # type: ignore[arg-type]
                       span=span)


def from_node(n: FormulaNode) -> Formula:
    span = Span(*n.span) if n.span is not None else None
    if n.op == "atom":
        if n.atom is not None:
            return Atom.of(n.atom, span)
        return Atom(n.text or "", span=span)
    return _BY_SYMBOL[n.op](*(from_node(a) for a in n.args), span=span)
