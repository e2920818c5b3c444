"""The type rules of the condition language, once: what may be compared with or assigned to
what, in which unit.

Both places that read conditions judge them here: lint (`compiler/lint/types.py`, which walks
a spec and reports every problem with its position) and the lowering (`conditions.Lowerer`,
which refuses the first problem of a spec, a `verify` step or a goal it is asked to lower).
So a condition lint accepts is one the verifier can evaluate, and both explain a refusal in
the same words. Each rule returns the problem as an `Issue` (None when it holds); the caller
decides whether to collect or to raise.

Types: the subject of a comparison (a state variable, a control's setting, an LED, a mode, a
parameter, `$value`/`$seconds`) has a `VType`. An LED is an enum over OFF and ON and a mode a
boolean; the lowering expands both into their predicates.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:  # the check path imports this module without the IR models or pint
    from macoplanner.ir_schema import expr as X
    from macoplanner.ir_schema.span import Span

ORDERING = frozenset({"<", "<=", ">", ">="})
LED_VALUES = ("OFF", "ON")


@dataclass(frozen=True)
class VType:
    """The type of an operand: what values the other side of a comparison may take
    (`what` names it in messages). "any": the value of an action rule on several controls."""

    kind: Literal["enum", "bool", "number", "any"]
    values: tuple[str, ...] = ()
    unit: str | None = None
    range: tuple[float, float] | None = None
    what: str = ""


ANY = VType("any")


@dataclass(frozen=True)
class Issue:
    """A broken type rule: a diagnostic code, where, what and a hint."""

    code: str
    span: Span | None
    message: str
    help: str | None = None


def describe(t: VType) -> str:
    if t.kind == "enum":
        return "an enum"
    if t.kind == "bool":
        return "a boolean"
    if t.kind == "number":
        return f"a number in {t.unit}" if t.unit else "a number"
    return "a value"


def article(noun: str) -> str:
    return ("an " if noun[:1] in "aeiou" else "a ") + noun


def listing(values: tuple[str, ...] | list[str]) -> str:
    vals = list(dict.fromkeys(values))
    if len(vals) > 8:
        vals = vals[:8] + ["…"]
    return ", ".join(vals) if vals else "(none)"


def suggest(word: str, candidates: tuple[str, ...] | list[str]) -> str | None:
    from macoplanner.grammar.diagnostics import did_you_mean

    guess = did_you_mean(word, candidates)
    return f"did you mean '{guess}'?" if guess and guess != word else None


# ------------------------------------------------------------------ rules


def ordering(op: str, t: VType, span: Span | None) -> Issue | None:
    """`<`, `<=`, `>`, `>=` compare numbers only."""
    if op not in ORDERING or t.kind not in ("enum", "bool"):
        return None
    return Issue("E013", span, f"'{op}' compares numbers, but {t.what} is {describe(t)}",
                 "use == or != with " + ("true or false" if t.kind == "bool"
                                         else f"one of {listing(t.values)}"))


def literal(t: VType, o: X.Operand, all_values: tuple[str, ...] | list[str], *,
            value_code: str = "E012", check_range: bool = False) -> Issue | None:
    """Whether the literal `o` (a value name, true/false or a quantity) fits type `t`."""
    from macoplanner.ir_schema import expr as X

    if t.kind == "any":
        if isinstance(o, X.Ref) and o.name not in all_values:
            return Issue(value_code, o.span, f"'{o.name}' is not a value of any variable or "
                         "control", suggest(o.name, all_values))
        if isinstance(o, X.Quantity) and o.unit is not None:
            return Issue("E013", o.span, f"{t.what or 'the value'} of an action rule on several "
                         f"controls cannot be compared with {X.operand_text(o)}",
                         "write a plain number or a position")
        return None
    if t.kind == "enum":
        if isinstance(o, X.Ref):
            if o.name in t.values:
                return None
            return Issue(value_code, o.span, f"'{o.name}' is not a value of {t.what}",
                         suggest(o.name, t.values)
                         or f"the values of {t.what} are {listing(t.values)}")
        return Issue("E013", o.span, f"{t.what} is an enum; it cannot take "
                     f"{X.operand_text(o)}", f"use one of {listing(t.values)}")
    if t.kind == "bool":
        if isinstance(o, X.BoolLit):
            return None
        return Issue("E013", o.span, f"{t.what} is a boolean; it cannot take "
                     f"{X.operand_text(o)}", "use true or false")
    if isinstance(o, X.Quantity):
        # (the subject's own unit was checked where it is declared: no need to ask pint)
        issue = (None if o.unit == t.unit else unit_known(o.unit, o.span)) \
            or same_dimension(t, o)
        if issue is None and check_range and t.range is not None:
            issue = in_range(t, o, value_code)
        return issue
    return Issue("E013", o.span, f"{t.what} is {describe(t)}; it cannot take "
                 f"{X.operand_text(o)}", f"write a number{' in ' + t.unit if t.unit else ''}")


def compatible(t: VType, s: VType, where: Span | None, *, assign: bool = False
               ) -> Issue | None:
    """Whether `s` can be compared with `t` (or, `assign`, written into `t`: every value of
    an enum must then be one of `t`'s). pint is asked only about two different units, so the
    check path's goals and verify conditions in the subject's own unit never load it."""
    from macoplanner.ir_schema import units as U  # (cheap: pint loads on its first question)

    if "any" in (t.kind, s.kind):
        return None
    if t.kind != s.kind:
        return Issue("E013", where, f"{s.what} is {describe(s)} but {t.what} is {describe(t)}")
    if t.kind == "enum" and t.values and s.values:
        if assign and not set(s.values) <= set(t.values):
            extra = sorted(set(s.values) - set(t.values))
            one = len(extra) == 1
            return Issue("E012", where, f"{', '.join(extra)} {'is' if one else 'are'} not "
                         f"{'a value' if one else 'values'} of {t.what}")
        if not set(t.values) & set(s.values):
            return Issue("E013", where, f"{s.what} and {t.what} have no value in common")
    if t.kind == "number" and t.unit != s.unit and not U.same_dimension(t.unit, s.unit):
        if U.is_unit(t.unit) and U.is_unit(s.unit):
            return Issue("E014", where, f"{s.what} is in {_unit(s.unit)} but {t.what} is in "
                         f"{_unit(t.unit)}", f"the dimensions differ: {U.dimension(s.unit)} vs "
                         f"{U.dimension(t.unit)}")
        return Issue("E014", where, f"{s.what} and {t.what} have no common unit")
    return None


def delta(op: str, t: VType, span: Span | None) -> Issue | None:
    """`+=` and `-=` change numbers only."""
    if op == "=" or t.kind in ("number", "any"):
        return None
    return Issue("E013", span, f"'{op}' needs a number, but {t.what} is {describe(t)}",
                 "use =")


def unit_known(unit: str | None, where: Span | None) -> Issue | None:
    from macoplanner.ir_schema import units as U

    if unit is None or U.is_unit(unit):
        return None
    return Issue("E014", where, f"unknown unit '{unit}'",
                 "units are pint units: s, min, h, mm, deg, degC, Hz, rpm, N, V, mW, %")


def same_dimension(t: VType, q: X.Quantity) -> Issue | None:
    """A plain number takes the subject's unit; a unit must be of the same dimension."""
    from macoplanner.ir_schema import expr as X
    from macoplanner.ir_schema import units as U

    if q.unit is None or q.unit == t.unit or U.same_dimension(t.unit, q.unit) \
            or not U.is_unit(t.unit):
        return None  # (a subject's unknown unit is reported where it is declared)
    return Issue("E014", q.span, f"{X.operand_text(q)} does not fit {t.what}, which is "
                 f"{describe(t) if t.unit else 'a plain number'}",
                 f"the dimensions differ: {U.dimension(q.unit)} vs {U.dimension(t.unit)}")


def in_range(t: VType, q: X.Quantity, code: str) -> Issue | None:
    from macoplanner.ir_schema import expr as X
    from macoplanner.ir_schema import units as U

    assert t.range is not None
    if q.unit is None or q.unit == t.unit:
        v = q.value
    else:
        try:
            v = U.convert(q.value, q.unit, t.unit)
        except U.UnitError:
            return None
    lo, hi = t.range
    if lo <= v <= hi:
        return None
    return Issue(code, q.span, f"{X.operand_text(q)} is outside the range of {t.what}",
                 f"the range is [{X.fmt_number(lo)}, {X.fmt_number(hi)}]"
                 + (f" {t.unit}" if t.unit else ""))


def _unit(u: str | None) -> str:
    return u if u else "no unit"
