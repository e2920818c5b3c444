"""State conditions: the one semantics of every condition the checker evaluates.

Preconditions, effect guards (`when`), auto-transition triggers, safety triggers, mode
predicates, LED logic, FSM guards, `verify` steps and the state atoms of LTLf rules are all
lowered here, once, from the IR's expression trees into small resolved trees (`LCond`): names
are bound to slots, types checked by the shared rules of `semantics.types` (lint's too), units
converted to the unit of the variable they are compared with, modes and LEDs expanded into
their predicates. Every evaluator of a lowered tree comes from one definition (the comparison
table `CMP` and the Kleene connectives `CONNECTIVES`), in two logics that agree on fully known
states (property tests check it):

* `python_source` turns it into a two-valued Python expression over the state list `s` and
  the action context `A`, compiled once per device: the fast path of the rollout;
* `kleene_source` into the three-valued one, and `eval3` interprets it, in Kleene's logic,
  where `None` means "depends on an unknown value": used whenever Abs() left a value unknown,
  so that nothing that depends on an unknown value is ever silently true.

Lowered trees are tuples (hashable, picklable, cheap to store in the compiled cache):

    ("const", bool)                      ("truth", slot)        a boolean variable is true
    ("cmp", op, term, term)              ("pat", index)         the step's action matches
    ("not", c)   ("and", (c, ...))   ("or", (c, ...))           pattern `index`

and terms are ("slot", i, affine|None), ("const", v), ("arg", k, affine|None) with k = 1 for
`$value` and k = 2 for `$seconds`; an affine (scale, offset) converts a number to the unit of
the other side. The action context is `A = (pattern bits, $value, $seconds)`.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from macoplanner.compiler.semantics import types as T
from macoplanner.compiler.semantics.symtab import SlotInfo, Symbols
from macoplanner.compiler.semantics.types import VType
from macoplanner.compiler.semantics.unitconv import UnitTable
from macoplanner.compiler.semantics.values import UNKNOWN
from macoplanner.ir_schema import kinds as K

LCond = tuple[Any, ...]
Term = tuple[Any, ...]
Subject = tuple[Any, VType, bool]  # (term or lowered predicate, its type, predicate?)
TRUE: LCond = ("const", True)
FALSE: LCond = ("const", False)
NO_ACTION: tuple[int, Any, Any] = (0, None, None)
CondFn = Callable[[list[Any], tuple[Any, ...]], Any]



class LowerError(Exception):
    """A condition that names unknown things or mixes types; carries a diagnostic code."""

    def __init__(self, code: str, message: str, span: Any = None, help: str | None = None):
        super().__init__(message)
        self.code = code
        self.message = message
        self.span = span
        self.help = help


    @classmethod
    def of(cls, issue: T.Issue) -> LowerError:
        return cls(issue.code, issue.message, issue.span, issue.help)


def _check(issue: T.Issue | None) -> None:
    """Refuse a broken type rule (the rules are `semantics.types`, shared with lint)."""
    if issue is not None:
        raise LowerError.of(issue)


# ------------------------------------------------------------------ lowering


class Lowerer:
    """IR expressions → lowered trees, against one device's symbols.

    `patterns` allocates pattern indices (compile time); without it, as for a plan's `verify`
    condition, an action pattern is false, since no pattern matches a verify step. `value`
    types `$value` inside an action rule; `seconds` allows `$seconds` (wait rules).
    """

    def __init__(self, symbols: Symbols, units: UnitTable, patterns: Any = None, *,
                 value: VType | None = None, seconds: bool = False,
                 modes: Any = None) -> None:
        self.sym = symbols
        self.units = units
        self.patterns = patterns
        self.value = value
        self.seconds = seconds
        self.modes = modes  # compile time: lowers modes and LEDs on first use (`Definitions`)

    def with_args(self, value: VType | None, seconds: bool) -> Lowerer:
        return Lowerer(self.sym, self.units, self.patterns, value=value, seconds=seconds,
                       modes=self.modes)

    def _led(self, name: str, span: Any) -> LCond:
        if self.modes is not None:
            return self.modes.lower(name, span)
        return self.sym.controls[name].lit

    # -- conditions
    def lower(self, e: Any) -> LCond:
        from macoplanner.ir_schema import expr as X

        if isinstance(e, X.BoolLit):
            return TRUE if e.value else FALSE
        if isinstance(e, X.Not):
            return negate(self.lower(e.arg))
        if isinstance(e, X.And):
            return conj([self.lower(a) for a in e.args])
        if isinstance(e, X.Or):
            return disj([self.lower(a) for a in e.args])
        if isinstance(e, X.Implies):
            return disj([negate(self.lower(e.left)), self.lower(e.right)])
        if isinstance(e, X.Ref):
            return self._bool_ref(e)
        if isinstance(e, X.Pattern):
            if self.patterns is None:
                return FALSE
            return ("pat", self.patterns.index(e))
        if isinstance(e, X.Cmp):
            return self._cmp(e)
        raise LowerError("E013", f"not a condition: {type(e).__name__}", getattr(e, "span", None))

    def _bool_ref(self, r: Any) -> LCond:
        name = r.name
        sym = self.sym
        if self._is_mode(name):
            return self._mode(name, r.span)
        c = sym.controls.get(name)
        if c is not None and K.of(c.kind).lamp:
            return self._led(name, r.span)
        slot = sym.slot_of(name)
        if slot is not None:
            info = sym.slots[slot]
            if info.type == "bool":
                return ("truth", slot)
            raise LowerError("E013", f"'{name}' is {T.describe(_slot_type(info, name))}, not "
                             "a condition",
                             r.span, _compare_help(name, info.values))
        raise self._undefined(name, r.span)

    def _cmp(self, e: Any) -> LCond:
        from macoplanner.ir_schema import expr as X

        left, op, right = e.left, e.op, e.right
        ls, rs = self._subject(left), self._subject(right)
        if ls is None and rs is None:  # a mode compared with true/false
            ls, rs = self._mode_subject(left), self._mode_subject(right)
        if ls is None and rs is not None:
            left, right, ls, op = right, left, rs, FLIP[op]
        if ls is None:
            return self._fold(left, op, right, e.span)
        term, vt, predicate = ls
        _check(T.ordering(op, vt, e.span))
        if predicate:  # an LED or a mode: its predicate, or its negation
            value = isinstance(right, X.Ref) and right.name in vt.values  # ON/OFF first
            if not value and (self._subject(right) or self._mode_subject(right)):
                raise LowerError("E013", f"cannot compare {X.operand_text(left)} with "
                                 f"{X.operand_text(right)}", e.span)
            _check(T.literal(vt, right, tuple(self.sym.values)))
            want = right.name == "ON" if vt.kind == "enum" else right.value
            return term if (want == (op == "==")) else negate(term)
        return ("cmp", op, term, self._operand(right, vt, e.span))

    def _mode_subject(self, o: Any) -> Subject | None:
        from macoplanner.ir_schema import expr as X

        if isinstance(o, X.Ref) and self._is_mode(o.name):
            return self._mode(o.name, o.span), VType("bool", what=f"mode {o.name}"), True
        return None

    def _is_mode(self, name: str) -> bool:
        return name in self.sym.modes or (self.modes is not None and name in self.modes.names)

    def _mode(self, name: str, span: Any) -> LCond:
        if self.modes is not None:
            return self.modes.lower(name, span)
        return self.sym.modes[name]

    def _subject(self, o: Any) -> Subject | None:
        """(term, type, predicate?) if the operand reads the state, a parameter or the
        action; None for a literal. An LED's term is its lowered `lit` (predicate)."""
        from macoplanner.ir_schema import expr as X

        if isinstance(o, X.ParamRef):
            if o.name == "$value":
                if self.value is None:
                    raise LowerError("E013", "$value is only defined in toggle and rotate "
                                     "action rules", o.span)
                aff = (1.0, 0.0) if self.value.kind == "number" else None
                return ("arg", 1, aff), replace(self.value, what="$value"), False
            if o.name == "$seconds":
                if not self.seconds:
                    raise LowerError("E013", "$seconds is only defined in wait action rules",
                                     o.span)
                return ("arg", 2, (1.0, 0.0)), VType("number", unit="s", what="$seconds"), False
            raise LowerError("E010", f"unknown action argument '{o.name}'", o.span,
                             "the action model knows $value and $seconds")
        if not isinstance(o, X.Ref):
            return None
        sym = self.sym
        c = sym.controls.get(o.name)
        if c is not None and K.of(c.kind).lamp:
            return self._led(o.name, o.span), VType("enum", T.LED_VALUES, what=o.name), True
        slot = sym.slot_of(o.name)
        if slot is not None:
            info = sym.slots[slot]
            aff = (1.0, 0.0) if info.type == "number" else None
            return ("slot", slot, aff), _slot_type(info, o.name), False
        return None

    def _operand(self, o: Any, vt: VType, span: Any, *, assign: bool = False,
                 delta: bool = False) -> Term:
        """The other side of a comparison with (or, `assign`, a value written into) something
        of type `vt`, as a term in `vt`'s unit (`delta`: an amount added, without offset)."""
        from macoplanner.ir_schema import expr as X

        if isinstance(o, X.Ref) and vt.kind == "enum" and o.name in vt.values:
            return ("const", o.name)  # values have their own namespace (mode STOPPED)
        os_ = self._subject(o)
        if os_ is not None:
            oterm, ovt, predicate = os_
            if predicate:
                raise LowerError("E013", f"cannot use {X.operand_text(o)}, a condition, as "
                                 f"a value of {vt.what}", span)
            _check(T.compatible(vt, ovt, span, assign=assign))
            if vt.kind == "number" and ovt.kind == "number":
                return _convert_term(oterm, self.units, ovt.unit, vt.unit, span, delta)
            return oterm
        q = self._quantity(o)
        if q is not None and isinstance(o, X.Ref):  # a parameter: its nominal value
            _check(T.compatible(vt, VType("number", unit=q[1], what=o.name), span))
        else:
            _check(T.literal(vt, o, tuple(self.sym.values)))
        if isinstance(o, X.Ref) and q is None:
            return ("const", o.name)
        if isinstance(o, X.BoolLit):
            return ("const", o.value)
        assert q is not None
        if vt.kind == "any":
            return ("const", q[0])
        return _convert_term(("const", q[0]), self.units, q[1], vt.unit, span, delta)

    def _quantity(self, o: Any) -> tuple[float, str | None] | None:
        from macoplanner.ir_schema import expr as X

        if isinstance(o, X.Quantity):
            return (o.value, o.unit)
        if isinstance(o, X.Ref) and o.name in self.sym.params:
            return self.sym.params[o.name]
        return None

    def _fold(self, left: Any, op: str, right: Any, span: Any) -> LCond:
        """A comparison of two literals (`5 min == 300 s`): decided now."""
        from macoplanner.ir_schema import expr as X

        lq, rq = self._quantity(left), self._quantity(right)
        if lq is not None and rq is not None:
            r = _convert_term(("const", rq[0]), self.units, rq[1], lq[1], span)[1]
            return TRUE if CMP[op](lq[0], r) else FALSE
        if isinstance(left, X.BoolLit) and isinstance(right, X.BoolLit) and op in ("==", "!="):
            return TRUE if CMP[op](left.value, right.value) else FALSE
        for o in (left, right):
            if isinstance(o, X.Ref) and o.name not in self.sym.values:
                raise self._undefined(o.name, span)
        raise LowerError("E013", f"comparison of two constants: {X.operand_text(left)} {op} "
                         f"{X.operand_text(right)}", span)

    def _undefined(self, name: str, span: Any) -> LowerError:
        from macoplanner.grammar.diagnostics import did_you_mean

        pool = [*self.sym.slot_index, *self.sym.controls, *self.sym.modes, *self.sym.params]
        guess = did_you_mean(name, pool)
        return LowerError("E010", f"unknown name '{name}'", span,
                          f"did you mean '{guess}'?" if guess else None)

    # -- effect values
    def lower_value(self, o: Any, slot: int, delta: bool, span: Any) -> Term:
        """The right-hand side of `set VAR op VALUE` as a term in VAR's type and unit
        (`delta`: the value is added, so a unit's offset does not apply)."""
        info = self.sym.slots[slot]
        vt = _slot_type(info, info.name)
        _check(T.delta("+=" if delta else "=", vt, span))
        return self._operand(o, vt, span, assign=True, delta=delta)


def _convert_term(term: Term, units: UnitTable, from_unit: str | None, to_unit: str | None,
                  span: Any, delta: bool = False) -> Term:
    try:
        scale, offset = units.affine(from_unit, to_unit)
    except ValueError as err:
        raise LowerError("E014", str(err), span) from None
    if delta:
        offset = 0.0
    if term[0] == "const":
        convert = units.convert_delta if delta else units.convert
        return ("const", convert(term[1], from_unit, to_unit))
    a, b = term[2] or (1.0, 0.0)
    return (term[0], term[1], (a * scale, b * scale + offset))


def _slot_type(info: SlotInfo, name: str) -> VType:
    return VType(info.type, info.values, info.unit, info.range, name)  # type: ignore[arg-type]


def _compare_help(name: str, values: tuple[str, ...]) -> str | None:
    return f"compare it with a value, e.g. {name} == {values[0]}" if values else None


# ------------------------------------------------------------------ tree algebra


def negate(c: LCond) -> LCond:
    if c[0] == "const":
        return FALSE if c[1] else TRUE
    if c[0] == "not":
        return c[1]
    return ("not", c)


def conj(cs: list[LCond]) -> LCond:
    out: list[LCond] = []
    for c in cs:
        if c == FALSE:
            return FALSE
        if c == TRUE:
            continue
        out.extend(c[1] if c[0] == "and" else (c,))
    if not out:
        return TRUE
    return out[0] if len(out) == 1 else ("and", tuple(out))


def disj(cs: list[LCond]) -> LCond:
    out: list[LCond] = []
    for c in cs:
        if c == TRUE:
            return TRUE
        if c == FALSE:
            continue
        out.extend(c[1] if c[0] == "or" else (c,))
    if not out:
        return FALSE
    return out[0] if len(out) == 1 else ("or", tuple(out))


def deps(c: LCond | Term) -> frozenset[int]:
    """The slots a lowered condition or term reads."""
    out: set[int] = set()
    stack: list[Any] = [c]
    while stack:
        n = stack.pop()
        tag = n[0]
        if tag in ("slot", "truth"):
            out.add(n[1])
        elif tag == "cmp":
            stack.extend((n[2], n[3]))
        elif tag == "not":
            stack.append(n[1])
        elif tag in ("and", "or"):
            stack.extend(n[1])
    return frozenset(out)


def pattern_refs(c: LCond) -> frozenset[int]:
    """The pattern indices a lowered condition tests."""
    out: set[int] = set()
    stack: list[Any] = [c]
    while stack:
        n = stack.pop()
        if n[0] == "pat":
            out.add(n[1])
        elif n[0] == "not":
            stack.append(n[1])
        elif n[0] in ("and", "or"):
            stack.extend(n[1])
    return frozenset(out)


# ------------------------------------------------------------------ the logic, once
# Every evaluator of lowered trees is produced from these two tables: the comparison
# operators (their Python symbol and function) and the connectives of Kleene's strong
# three-valued logic (None = unknown), each with the Python keyword that is its restriction to
# known values. `eval3` interprets a tree with them; `python_source` generates two-valued code
# with the keywords, `kleene_source` three-valued code that calls the same functions.

CMP: dict[str, Callable[[Any, Any], bool]] = {
    "==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
    ">": operator.gt, ">=": operator.ge,
}
#: the mirror of each comparison: `a op b` is `b FLIP[op] a`
FLIP = {"==": "==", "!=": "!=", "<": ">", "<=": ">=", ">": "<", ">=": "<="}
ORDERING = frozenset({"<", "<=", ">", ">="})


def not3(v: bool | None) -> bool | None:
    return None if v is None else not v


def and3(*vs: bool | None) -> bool | None:
    """False if any conjunct is false, else unknown if any is unknown."""
    if False in vs:
        return False
    return None if None in vs else True


def or3(*vs: bool | None) -> bool | None:
    """True if any disjunct is true, else unknown if any is unknown."""
    if True in vs:
        return True
    return None if None in vs else False


#: connective → (its Kleene function, the Python keyword of its two-valued restriction)
CONNECTIVES: dict[str, tuple[Callable[..., bool | None], str]] = {
    "not": (not3, "not"), "and": (and3, "and"), "or": (or3, "or"),
}
_NAMESPACE: dict[str, Any] = {"__builtins__": {"float": float}, "U": UNKNOWN,
                              **{f"{tag}3": fn for tag, (fn, _) in CONNECTIVES.items()}}


# ------------------------------------------------------------------ generated code


def _const_src(v: Any) -> str:
    if isinstance(v, float) and math.isinf(v):
        return "float('inf')" if v > 0 else "-float('inf')"
    return repr(v)


def _read(t: Term) -> str | None:
    """The state or action value a term reads (None for a constant)."""
    if t[0] == "const":
        return None
    return f"s[{t[1]}]" if t[0] == "slot" else f"A[{t[1]}]"


def term_source(t: Term) -> str:
    base = _read(t)
    if base is None:
        return _const_src(t[1])
    aff = t[2]
    if aff is None or aff == (1.0, 0.0):
        return base
    scale, offset = aff
    if offset == 0.0:
        return f"({base} * {_const_src(scale)})"
    return f"({base} * {_const_src(scale)} + {_const_src(offset)})"


def _source(c: LCond, three: bool) -> str:
    tag = c[0]
    if tag == "const":
        return "True" if c[1] else "False"
    if tag == "truth":
        known = f"(s[{c[1]}] is True)"
        return f"(None if s[{c[1]}] is U else {known})" if three else known
    if tag == "pat":
        return f"((A[0] & {1 << c[1]}) != 0)"
    if tag == "cmp":
        known = f"({term_source(c[2])} {c[1]} {term_source(c[3])})"
        reads = [r for r in (_read(c[2]), _read(c[3])) if r is not None]
        if three and reads:
            return f"(None if {' or '.join(f'{r} is U' for r in reads)} else {known})"
        return known
    fn, keyword = CONNECTIVES[tag]
    args = [_source(x, three) for x in ((c[1],) if tag == "not" else c[1])]
    if three:
        return f"{tag}3({', '.join(args)})"
    if tag == "not":
        return f"(not {args[0]})"
    return "(" + f" {keyword} ".join(args) + ")"


def python_source(c: LCond) -> str:
    """A Python expression over `s` (state list) and `A` (action context) that is True or
    False exactly where `eval3` is, on states without unknown values."""
    return _source(c, False)


def kleene_source(c: LCond) -> str:
    """`python_source` in three-valued logic: None where the value depends on an unknown."""
    return _source(c, True)


def kleene_term_source(t: Term) -> str:
    r = _read(t)
    return term_source(t) if r is None else f"(U if {r} is U else {term_source(t)})"


def function_sources(conds: Sequence[LCond], terms: Sequence[Term], three: bool) -> list[str]:
    """`def c{i}(s, A)` for each condition and `def v{i}(s, A)` for each effect value."""
    tsrc = kleene_term_source if three else term_source
    return ([f"def c{i}(s, A):\n    return {_source(c, three)}" for i, c in enumerate(conds)]
            + [f"def v{i}(s, A):\n    return {tsrc(t)}" for i, t in enumerate(terms)])


def compile_function(c: LCond, three: bool = False) -> CondFn:
    """One lowered condition as a Python function (two- or three-valued)."""
    return compile_functions([c], [], three)[0][0]


def compile_functions(conds: Sequence[LCond], terms: Sequence[Term], three: bool
                      ) -> tuple[list[CondFn], list[CondFn]]:
    """Conditions and effect values as Python functions, generated as one module (one
    `compile` for a whole device): two-valued, or three-valued where UNKNOWN propagates."""
    ns = dict(_NAMESPACE)
    source = "\n".join(function_sources(conds, terms, three)) + "\n"
    exec(compile(source, "<conditions>", "exec"), ns)
    return ([ns[f"c{i}"] for i in range(len(conds))],
            [ns[f"v{i}"] for i in range(len(terms))])


# ------------------------------------------------------------------ the interpreter


def term3(t: Term, s: list[Any], A: tuple[Any, ...]) -> Any:
    tag = t[0]
    if tag == "const":
        return t[1]
    v = s[t[1]] if tag == "slot" else A[t[1]]
    if v is UNKNOWN:
        return UNKNOWN
    aff = t[2]
    if aff is None:
        return v
    return aff[0] * v + aff[1]


def eval3(c: LCond, s: list[Any], A: tuple[Any, ...] = NO_ACTION) -> bool | None:
    """Kleene's strong three-valued logic: None = depends on an unknown value. The
    interpreter for conditions met once (goals, verify steps, explorations): the connectives
    short-circuit as their functions in `CONNECTIVES` define."""
    tag = c[0]
    if tag == "const":
        return c[1]
    if tag == "truth":
        v = s[c[1]]
        return None if v is UNKNOWN else v is True
    if tag == "pat":
        return (A[0] >> c[1]) & 1 == 1
    if tag == "cmp":
        left, right = term3(c[2], s, A), term3(c[3], s, A)
        if left is UNKNOWN or right is UNKNOWN:
            return None
        return CMP[c[1]](left, right)
    if tag == "not":
        return not3(eval3(c[1], s, A))
    stop = tag == "or"  # the value that decides the connective on its own
    result: bool | None = not stop
    for x in c[1]:
        v = eval3(x, s, A)
        if v is stop:
            return stop
        if v is None:
            result = None
    return result
