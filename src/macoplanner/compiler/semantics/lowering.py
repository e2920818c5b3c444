"""Lowering: IR expressions → the lowered trees of `conditions`, against one device's symbols.

Names are bound to slots, types checked by the shared rules of `semantics.types` (lint's too),
units converted to the unit of the variable they are compared with, modes and LEDs expanded
into their predicates. This is compile-time work (and a plan's `verify` or a task's goal that
the compiled table does not hold): the warm check path evaluates lowered trees without it.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from macoplanner.compiler.semantics import types as T
from macoplanner.compiler.semantics.conditions import (
    CMP,
    FALSE,
    FLIP,
    TRUE,
    LCond,
    Term,
    conj,
    disj,
    negate,
)
from macoplanner.compiler.semantics.symtab import SlotInfo, Symbols
from macoplanner.compiler.semantics.types import VType
from macoplanner.compiler.semantics.unitconv import UnitTable
from macoplanner.ir_schema import kinds as K

Subject = tuple[Any, VType, bool]  # (term or lowered predicate, its type, predicate?)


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
