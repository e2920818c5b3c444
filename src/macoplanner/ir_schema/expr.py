"""State conditions and action patterns: the one expression language of the IR.

Conditions (preconditions, guards, mode predicates, LED logic, verify steps, rule templates)
are propositional formulas over comparisons, booleans, mode names and action patterns, with
the operators of LTLf (docs/spec-language.md). `to_text` is the canonical concrete syntax: `fmt` prints
it, rule templates turn it into LTLf atoms, and messages quote it, so there is one rendering.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from macoplanner.ir_schema.span import Span

Primitive = Literal["move_to", "press", "toggle", "rotate", "verify", "wait"]
PRIMITIVES: tuple[str, ...] = ("move_to", "press", "toggle", "rotate", "verify", "wait")
CMP_OPS: tuple[str, ...] = ("==", "!=", "<", "<=", ">", ">=")


class _Node(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")
    span: Span | None = Field(default=None, exclude=False, repr=False)


class Quantity(_Node):
    """A number with an optional unit as written (`300 s`, `5 min`, `20 degC`)."""

    kind: Literal["quantity"] = "quantity"
    value: float
    unit: str | None = None


class Ref(_Node):
    """A name: state variable, enum value, mode, control, parameter, or boolean variable."""

    kind: Literal["ref"] = "ref"
    name: str


class BoolLit(_Node):
    kind: Literal["bool"] = "bool"
    value: bool


class ParamRef(_Node):
    """An action's own argument inside the action model: `$value`, `$seconds`."""

    kind: Literal["param"] = "param"
    name: str


Operand = Annotated[Quantity | Ref | BoolLit | ParamRef, Field(discriminator="kind")]


class TargetName(_Node):
    kind: Literal["name"] = "name"
    name: str


class TargetAny(_Node):
    """`*`: any control."""

    kind: Literal["any"] = "any"


class TargetKind(_Node):
    """`any button`: any control of one kind."""

    kind: Literal["of_kind"] = "of_kind"
    control_kind: str


Target = Annotated[TargetName | TargetAny | TargetKind, Field(discriminator="kind")]


class Wildcard(_Node):
    kind: Literal["wildcard"] = "wildcard"


PatternValue = Annotated[Ref | Quantity | Wildcard, Field(discriminator="kind")]


class Pattern(_Node):
    """An action pattern `press(OFF_BUTTON)`, `toggle(DIRECTION, *)`, `press(any button)`.

    As a condition it is true at a trace position whose action matches it.
    """

    kind: Literal["pattern"] = "pattern"
    primitive: Literal["move_to", "press", "toggle", "rotate", "wait"]
    target: Target | None = None
    value: PatternValue | None = None


class Cmp(_Node):
    kind: Literal["cmp"] = "cmp"
    left: Operand
    op: Literal["==", "!=", "<", "<=", ">", ">="]
    right: Operand


class Not(_Node):
    kind: Literal["not"] = "not"
    arg: Expr


class And(_Node):
    kind: Literal["and"] = "and"
    args: tuple[Expr, ...]


class Or(_Node):
    kind: Literal["or"] = "or"
    args: tuple[Expr, ...]


class Implies(_Node):
    kind: Literal["implies"] = "implies"
    left: Expr
    right: Expr


Expr = Annotated[
    Cmp | Ref | BoolLit | Pattern | Not | And | Or | Implies, Field(discriminator="kind")
]

for _m in (Not, And, Or, Implies):
    _m.model_rebuild()


# ------------------------------------------------------------------ canonical text

_PREC = {"implies": 1, "or": 2, "and": 3, "not": 4}


def fmt_number(value: float) -> str:
    """Shortest text that reads back to the same float (`300`, `2.5`, `-40`).

    Always positional: the spec grammar has no exponent syntax, so `1e-07` would not parse.
    """
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    text = repr(value)
    if "e" in text:
        from decimal import Decimal

        text = format(Decimal(text), "f")
    return text


def operand_text(op: Quantity | Ref | BoolLit | ParamRef | Wildcard) -> str:
    if isinstance(op, Quantity):
        return fmt_number(op.value) + (f" {op.unit}" if op.unit else "")
    if isinstance(op, Ref):
        return op.name
    if isinstance(op, BoolLit):
        return "true" if op.value else "false"
    if isinstance(op, ParamRef):
        return op.name
    return "*"


def target_text(t: TargetName | TargetAny | TargetKind) -> str:
    if isinstance(t, TargetName):
        return t.name
    if isinstance(t, TargetAny):
        return "*"
    return f"any {t.control_kind}"


def pattern_text(p: Pattern) -> str:
    if p.target is None:
        return p.primitive
    args = [target_text(p.target)]
    if p.value is not None:
        args.append(operand_text(p.value))
    return f"{p.primitive}({', '.join(args)})"


def to_text(e: Expr, parent: int = 0) -> str:
    """Canonical concrete syntax with minimal parentheses; parses back to an equal tree."""
    if isinstance(e, Cmp):
        return f"{operand_text(e.left)} {e.op} {operand_text(e.right)}"
    if isinstance(e, Ref | BoolLit):
        return operand_text(e)
    if isinstance(e, Pattern):
        return pattern_text(e)
    prec = _PREC[e.kind]
    if isinstance(e, Not):
        # `!(load == ON)`, not `!load == ON`: the same tree, but it reads right.
        inner = to_text(e.arg, prec)
        s = f"!({inner})" if isinstance(e.arg, Cmp) else "!" + inner
    elif isinstance(e, And):
        s = " & ".join(to_text(a, prec + 1) for a in e.args)
    elif isinstance(e, Or):
        s = " | ".join(to_text(a, prec + 1) for a in e.args)
    else:  # Implies is right-associative
        s = f"{to_text(e.left, prec + 1)} -> {to_text(e.right, prec)}"
    return f"({s})" if prec < parent else s


def atoms_of(e: Expr) -> list[Cmp | Ref | BoolLit | Pattern]:
    """The atoms of a condition, left to right."""
    if isinstance(e, Not):
        return atoms_of(e.arg)
    if isinstance(e, And | Or):
        return [a for x in e.args for a in atoms_of(x)]
    if isinstance(e, Implies):
        return atoms_of(e.left) + atoms_of(e.right)
    return [e]
