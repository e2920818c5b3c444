"""The typed state space of a compiled device, as z3 terms.

The semantic checks reason over the conditions the checker itself evaluates (`checker.
conditions` lowered trees: names bound to slots, units converted, modes and LEDs expanded), so
what lint proves is about exactly what the verifier decides. Each slot becomes a z3 variable
of its declared type: a boolean, an integer standing for an enum value (one id per value name
across the device, so that two enum variables compare by value name), or a real within the
declared range. Action patterns inside a condition are free booleans unless the caller fixes
them (the action of the step is known).
"""

from __future__ import annotations

import itertools
import operator
from collections.abc import Iterable, Mapping, Sequence
from fractions import Fraction
from typing import Any

from macoplanner.compiler.semantics.symtab import Symbols

_OPS = {"==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
        ">": operator.gt, ">=": operator.ge}


class Unsupported(Exception):
    """A lowered tree the encoding cannot read (an action argument outside an action rule)."""


class StateSpace:
    """z3 variables for the slots of one device, created on demand with their domains."""

    def __init__(self, symbols: Symbols) -> None:
        import z3

        self.z3 = z3
        self.sym = symbols
        self._vars: dict[int, Any] = {}
        self._domain: dict[int, list[Any]] = {}
        self._ids: dict[str, int] = {}
        self._pats: dict[int, Any] = {}
        for s in symbols.slots:
            for v in s.values:
                self.value_id(v)

    def value_id(self, name: str) -> int:
        i = self._ids.get(name)
        if i is None:
            i = self._ids[name] = len(self._ids)
        return i

    def var(self, slot: int) -> Any:
        v = self._vars.get(slot)
        if v is None:
            z3 = self.z3
            info = self.sym.slots[slot]
            name = f"{info.name}#{slot}"
            if info.type == "bool":
                v = z3.Bool(name)
                dom: list[Any] = []
            elif info.type == "enum":
                v = z3.Int(name)
                dom = [z3.Or(*[v == self.value_id(x) for x in info.values])]
            else:
                v = z3.Real(name)
                dom = []
                if info.range is not None:
                    dom = [v >= real(info.range[0]), v <= real(info.range[1])]
            self._vars[slot] = v
            self._domain[slot] = dom
        return v

    def pattern(self, index: int) -> Any:
        p = self._pats.get(index)
        if p is None:
            p = self._pats[index] = self.z3.Bool(f"pattern#{index}")
        return p

    def domains(self, slots: Iterable[int] | None = None) -> list[Any]:
        """The type constraints of the given slots (default: every slot created so far)."""
        chosen = list(self._vars) if slots is None else list(slots)
        for s in chosen:
            self.var(s)
        return [c for s in chosen for c in self._domain[s]]

    # -- encoding
    def cond(self, c: tuple[Any, ...], pats: Mapping[int, bool] | None = None) -> Any:
        """A lowered condition; `pats` fixes the truth of action patterns (else free)."""
        z3 = self.z3
        tag = c[0]
        if tag == "const":
            return z3.BoolVal(bool(c[1]))
        if tag == "truth":
            return self.var(c[1])
        if tag == "pat":
            if pats is not None:
                return z3.BoolVal(bool(pats.get(c[1], False)))
            return self.pattern(c[1])
        if tag == "cmp":
            return _OPS[c[1]](self.term(c[2]), self.term(c[3]))
        if tag == "not":
            return z3.Not(self.cond(c[1], pats))
        args = [self.cond(x, pats) for x in c[1]]
        if tag == "and":
            return z3.And(*args) if args else z3.BoolVal(True)
        return z3.Or(*args) if args else z3.BoolVal(False)

    def term(self, t: tuple[Any, ...]) -> Any:
        z3 = self.z3
        tag = t[0]
        if tag == "const":
            v = t[1]
            if isinstance(v, bool):
                return z3.BoolVal(v)
            if isinstance(v, str):
                return z3.IntVal(self.value_id(v))
            return real(float(v))
        if tag != "slot":
            raise Unsupported("an action argument ($value, $seconds) outside an action rule")
        v = self.var(t[1])
        aff = t[2]
        if aff is None or tuple(aff) == (1.0, 0.0):
            return v
        return v * real(aff[0]) + real(aff[1])

    # -- decoding
    def value(self, model: Any, slot: int) -> Any:
        """The model's value of a slot (completing unconstrained ones)."""
        info = self.sym.slots[slot]
        val = model.eval(self.var(slot), model_completion=True)
        if info.type == "bool":
            return self.z3.is_true(val)
        if info.type == "enum":
            names = {self.value_id(x): x for x in info.values}
            return names.get(val.as_long(), info.values[0] if info.values else None)
        return _number(val)

    def solve(self, constraints: Sequence[Any], slots: Iterable[int]) -> dict[int, Any] | None:
        """Values of `slots` in some model of `constraints` (with the type constraints), or
        None when unsatisfiable."""
        z3 = self.z3
        s = z3.Solver()
        s.add(*constraints)
        s.add(*self.domains())
        if s.check() != z3.sat:
            return None
        m = s.model()
        return {i: self.value(m, i) for i in slots}


def real(x: float) -> Any:
    """The exact rational of a float (the checker compares floats exactly)."""
    import z3

    f = Fraction(x)
    return z3.RealVal(f"{f.numerator}/{f.denominator}")


def _number(val: Any) -> float:
    import z3

    if z3.is_rational_value(val):
        return float(val.as_fraction())
    if z3.is_algebraic_value(val):  # pragma: no cover - only with nonlinear constraints
        return float(val.approx(12).as_fraction())
    return float(str(val))


def all_valuations(space: StateSpace, conds: Sequence[tuple[Any, ...]],
                   limit: int = 1 << 16) -> list[tuple[bool, ...]]:
    """Every truth assignment of `conds` that some typed state realizes (AllSAT with
    blocking clauses). More than `limit` assignments: every assignment is returned (a sound
    over-approximation for the consistency constraint: nothing real is excluded)."""
    z3 = space.z3
    if not conds:
        return [()]
    flags = [z3.Bool(f"atom#{i}") for i in range(len(conds))]
    s = z3.Solver()
    s.add(*(f == space.cond(c) for f, c in zip(flags, conds, strict=True)))
    s.add(*space.domains())
    out: list[tuple[bool, ...]] = []
    while s.check() == z3.sat:
        m = s.model()
        val = tuple(z3.is_true(m.eval(f, model_completion=True)) for f in flags)
        out.append(val)
        if len(out) > limit:
            return list(itertools.product((False, True), repeat=len(conds)))
        s.add(z3.Or(*[f != z3.BoolVal(v) for f, v in zip(flags, val, strict=True)]))
    return out
