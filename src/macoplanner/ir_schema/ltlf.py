"""Immutable LTLf abstract syntax: the formula of every IR rule.

Atoms are typed: a spec's atom carries the IR's own condition (`Cmp`, `Ref`) or action
pattern (`Pattern`) and is identified by its canonical text, the key of DFA letters and
reports, printed from that tree and never parsed back. Nodes are frozen dataclasses. Each carries an optional source `span` that is excluded from
equality and hashing, so formulas parsed from different places compare equal when they say the
same thing. Hashes are cached on first use because formulas are dictionary keys everywhere
(DFA cache, translation closure) and a recursive re-hash per lookup would be quadratic.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

if TYPE_CHECKING:  # the engine imports this module: pydantic stays out of `ltl` and `check`
    from pydantic import GetCoreSchemaHandler
    from pydantic_core import core_schema

    from macoplanner.ir_schema import expr as X
    from macoplanner.ir_schema import span as S

    AtomExpr = X.Cmp | X.Ref | X.Pattern


class Span(NamedTuple):
    """Source position, 1-based; `end_column` is exclusive (the column after the last char)."""

    line: int
    column: int
    end_line: int
    end_column: int

    @staticmethod
    def of(s: S.Span | None) -> Span | None:
        """The position of an IR span (the file is the rule's)."""
        return None if s is None else Span(s.line, s.column, s.end_line, s.end_column)


class Formula:
    """Base class of all LTLf nodes."""

    __slots__ = ()
    #: Operator text in the concrete syntax ("" for leaves).
    symbol: ClassVar[str] = ""
    #: Binding strength used by `to_text`; larger binds tighter.
    prec: ClassVar[int] = 0

    @property
    def children(self) -> tuple[Formula, ...]:
        return ()

    def __str__(self) -> str:
        return to_text(self)

    @classmethod
    def __get_pydantic_core_schema__(cls, source: Any,
                                     handler: GetCoreSchemaHandler) -> core_schema.CoreSchema:
        """In the IR a formula is this tree; in JSON it is a `FormulaNode` tree."""
        from pydantic_core import core_schema

        from macoplanner.ir_schema.ltlf_json import FormulaNode, from_node, to_node

        node = handler.generate_schema(FormulaNode)
        from_json = core_schema.no_info_after_validator_function(from_node, node)
        return core_schema.json_or_python_schema(
            json_schema=from_json,
            python_schema=core_schema.union_schema(
                [core_schema.is_instance_schema(Formula), from_json]),
            serialization=core_schema.plain_serializer_function_ser_schema(
                to_node, return_schema=node))


def _span() -> Span | None:
    return field(default=None, compare=False, repr=False, kw_only=True)  # type: ignore[return-value]


def _cache() -> int | None:
    return field(default=None, compare=False, repr=False, init=False)  # type: ignore[return-value]


def _node(cls: type) -> type:
    """Frozen slotted dataclass whose hash is computed once and cached.

    The cached hash (of strings, so per-process) is never pickled: `__reduce__` rebuilds.
    """
    cls = dataclass(frozen=True, slots=True)(cls)
    names = tuple(f.name for f in fields(cls) if f.compare)
    extra = tuple(f.name for f in fields(cls) if f.kw_only)
    tag = cls.__name__

    def __hash__(self: Formula) -> int:
        h = self._hash  # type: ignore[attr-defined]
        if h is None:
            h = hash((tag, *(getattr(self, n) for n in names)))
            object.__setattr__(self, "_hash", h)
        return h

    def __reduce__(self: Formula) -> tuple[object, ...]:
        return (_rebuild, (type(self), tuple(getattr(self, n) for n in names),
                           {n: getattr(self, n) for n in extra}))

    cls.__hash__ = __hash__  # type: ignore[assignment]
    cls.__reduce__ = __reduce__  # type: ignore[assignment]
    return cls


def _rebuild(cls: type, args: tuple[object, ...], kwargs: dict[str, object]) -> Formula:
    return cls(*args, **kwargs)


@_node
class Top(Formula):
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "true"
    prec: ClassVar[int] = 9


@_node
class Bottom(Formula):
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "false"
    prec: ClassVar[int] = 9


@_node
class Atom(Formula):
    """A proposition identified by its canonical text (`press(OFF_BUTTON)`, `x < 5`).

    `expr` is what the text says, typed: a comparison, a boolean variable or mode, or an action
    pattern. Atoms made by the parser always have it; letters of exported guards do not.
    """

    text: str
    expr: AtomExpr | None = field(default=None, compare=False, repr=False, kw_only=True)
    span: Span | None = _span()
    _hash: int | None = _cache()
    prec: ClassVar[int] = 9

    @staticmethod
    def of(e: AtomExpr, span: Span | None = None) -> Atom:
        from macoplanner.ir_schema import expr as X

        return Atom(X.to_text(e), expr=e, span=span if span is not None else Span.of(e.span))


class Unary(Formula):
    """Operator with one operand `a`."""

    __slots__ = ()
    prec: ClassVar[int] = 8

    @property
    def children(self) -> tuple[Formula, ...]:
        return (self.a,)  # type: ignore[attr-defined]


class Binary(Formula):
    """Operator with operands `a` and `b`."""

    __slots__ = ()
    #: True when `a OP b OP c` groups as `a OP (b OP c)`.
    right_assoc: ClassVar[bool] = False

    @property
    def children(self) -> tuple[Formula, ...]:
        return (self.a, self.b)  # type: ignore[attr-defined]


@_node
class Not(Unary):
    """Negation."""

    a: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "!"


@_node
class Next(Unary):
    """Strong next: a next position exists and `a` holds there."""

    a: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "X"


@_node
class WeakNext(Unary):
    """Weak next: this is the last position, or `a` holds at the next one."""

    a: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "WX"


@_node
class Eventually(Unary):
    """`a` holds now or at some later position."""

    a: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "F"


@_node
class Always(Unary):
    """`a` holds now and at every later position."""

    a: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "G"


@_node
class Yesterday(Unary):
    """A previous position exists and `a` held there."""

    a: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "Y"


@_node
class Once(Unary):
    """`a` holds now or held at some earlier position."""

    a: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "O"


@_node
class Historically(Unary):
    """`a` holds now and held at every earlier position."""

    a: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "H"


@_node
class Until(Binary):
    """`b` holds now or later, and `a` holds at every position before that."""

    a: Formula
    b: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "U"
    prec: ClassVar[int] = 5
    right_assoc: ClassVar[bool] = True


@_node
class Release(Binary):
    """`b` holds up to and including the first position where `a` holds (or forever)."""

    a: Formula
    b: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "R"
    prec: ClassVar[int] = 5
    right_assoc: ClassVar[bool] = True


@_node
class WeakUntil(Binary):
    """`a U b`, or `a` holds at every position from now on."""

    a: Formula
    b: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "W"
    prec: ClassVar[int] = 5
    right_assoc: ClassVar[bool] = True


@_node
class Since(Binary):
    """`b` held now or earlier, and `a` has held at every position after that."""

    a: Formula
    b: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "S"
    prec: ClassVar[int] = 5
    right_assoc: ClassVar[bool] = True


@_node
class And(Binary):
    """Conjunction."""

    a: Formula
    b: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "&"
    prec: ClassVar[int] = 4


@_node
class Or(Binary):
    """Disjunction."""

    a: Formula
    b: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "|"
    prec: ClassVar[int] = 3


@_node
class Implies(Binary):
    """Implication."""

    a: Formula
    b: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "->"
    prec: ClassVar[int] = 2
    right_assoc: ClassVar[bool] = True


@_node
class Iff(Binary):
    """Equivalence."""

    a: Formula
    b: Formula
    span: Span | None = _span()
    _hash: int | None = _cache()
    symbol: ClassVar[str] = "<->"
    prec: ClassVar[int] = 1


UNARY_TYPES: tuple[type, ...] = (Not, Next, WeakNext, Eventually, Always, Yesterday, Once,
                                 Historically)
BINARY_TYPES: tuple[type, ...] = (Until, Release, WeakUntil, Since, And, Or, Implies, Iff)
PAST_TYPES: tuple[type, ...] = (Yesterday, Once, Historically, Since)
FUTURE_TYPES: tuple[type, ...] = (Next, WeakNext, Eventually, Always, Until, Release, WeakUntil)


# ------------------------------------------------------------------ helpers


def subformulas(f: Formula) -> Iterator[Formula]:
    """Every distinct subformula, children before parents (post-order), `f` last.

    Iterative so that deep formulas cannot exhaust the Python stack.
    """
    seen: set[Formula] = set()
    stack: list[tuple[Formula, bool]] = [(f, False)]
    while stack:
        g, expanded = stack.pop()
        if expanded:
            if g not in seen:
                seen.add(g)
                yield g
            continue
        if g in seen:
            continue
        stack.append((g, True))
        for c in reversed(g.children):
            stack.append((c, False))


def atoms(f: Formula) -> frozenset[str]:
    """Texts of the atoms occurring in `f`."""
    return frozenset(g.text for g in subformulas(f) if isinstance(g, Atom))


def has_past(f: Formula) -> bool:
    return any(isinstance(g, PAST_TYPES) for g in subformulas(f))


def depth(f: Formula) -> int:
    """Operator nesting depth (an atom has depth 0)."""
    memo: dict[Formula, int] = {}
    for g in subformulas(f):
        memo[g] = 1 + max((memo[c] for c in g.children), default=-1)
    return memo[f]


def to_text(f: Formula) -> str:
    """Canonical concrete syntax with the fewest parentheses that still re-parse to `f`.

    Unary operators are followed by a space unless their operand is itself a unary `!` chain,
    a parenthesised group or a leaf, which keeps `!a`, `G F a` and `X(a | b)` readable.
    """
    if isinstance(f, Top | Bottom):
        return f.symbol
    if isinstance(f, Atom):
        return f.text
    if isinstance(f, Unary):
        inner = to_text(f.a)
        if f.a.prec < f.prec:
            return f"{f.symbol}({inner})"
        if isinstance(f, Not):
            return "!" + inner
        return f"{f.symbol} {inner}"
    assert isinstance(f, Binary)
    left, right = to_text(f.a), to_text(f.b)
    # Same-level neighbours need parentheses on the side the grouping does not go to.
    if f.a.prec < f.prec or (f.a.prec == f.prec and f.right_assoc):
        left = f"({left})"
    if f.b.prec < f.prec or (f.b.prec == f.prec and not f.right_assoc):
        right = f"({right})"
    return f"{left} {f.symbol} {right}"


def from_condition(e: X.Expr, span: Span | None = None) -> Formula:
    from macoplanner.ir_schema import expr as X

    """A condition as a formula over its atoms (rule templates); `span` for nodes without one."""
    here = Span.of(e.span) or span
    if isinstance(e, X.BoolLit):
        return Top(span=here) if e.value else Bottom(span=here)
    if isinstance(e, X.Cmp | X.Ref | X.Pattern):
        return Atom.of(e, here)
    if isinstance(e, X.Not):
        return Not(from_condition(e.arg, span), span=here)
    if isinstance(e, X.Implies):
        return Implies(from_condition(e.left, span), from_condition(e.right, span), span=here)
    join = And if isinstance(e, X.And) else Or
    out = from_condition(e.args[0], span)
    for a in e.args[1:]:
        out = join(out, from_condition(a, span), span=here)
    return out


def template_formula(template: str, args: Sequence[X.Expr], span: Span | None = None) -> Formula:
    """The formula a rule template means, over its arguments (docs/spec-language.md, "Rule
    templates"); the nodes the template adds get `span`, the rule's. A `within` rule's formula
    is its untimed part: the time bound is `Rule.within`, checked on the waits of the plan."""
    f = [from_condition(a, span) for a in args]
    if template == "invariant":  # G e
        return Always(f[0], span=span)
    if template == "forbid":  # G(e -> !p), args (p, e)
        return Always(Implies(f[1], Not(f[0], span=span), span=span), span=span)
    if template == "precedence":  # G(p -> c | Y(!p S (c & !p))), args (c, p): every p needs
        # a c at it or strictly after the p before it (the c that held at one p is its own)
        fresh = And(f[0], Not(f[1], span=span), span=span)
        since = Since(Not(f[1], span=span), fresh, span=span)
        return Always(Implies(f[1], Or(f[0], Yesterday(since, span=span), span=span),
                              span=span), span=span)
    if template == "precedence_first":  # !p W c, args (c, p): a c before the first p only
        return WeakUntil(Not(f[1], span=span), f[0], span=span)
    if template in ("response", "response_within"):  # G(a -> F b)
        return Always(Implies(f[0], Eventually(f[1], span=span), span=span), span=span)
    if template == "next":  # b is the next step: G(a -> b) when a reads only the state and
        # b only the action taken from it (the same letter), else G(a -> X b)
        from macoplanner.ir_schema import expr as X

        def reads(g: Formula, action: bool) -> bool:
            return any(isinstance(h, Atom) and isinstance(h.expr, X.Pattern) is action
                       for h in subformulas(g))

        same = not reads(f[0], True) and not reads(f[1], False)
        then = f[1] if same else Next(f[1], span=span)
        return Always(Implies(f[0], then, span=span), span=span)
    if template == "absence":  # G(a -> G !b)
        return Always(Implies(f[0], Always(Not(f[1], span=span), span=span), span=span),
                      span=span)
    raise ValueError(f"not a rule template: {template}")


def atom_exprs(f: Formula) -> dict[str, AtomExpr | None]:
    """Canonical text → typed atom, for every atom of `f`."""
    return {g.text: g.expr for g in subformulas(f) if isinstance(g, Atom)}
