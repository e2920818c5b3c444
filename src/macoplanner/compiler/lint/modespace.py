"""Deciding mode predicates over the typed state space: overlaps and coverage.

Mode predicates are compiled to a small formula language over the state variables (LEDs and
modes used inside predicates are expanded). Over enum and bool variables, and number variables
compared only with constants, the state space is enumerated: each number variable takes one
representative value per interval cut by its constants, which decides every comparison with a
constant exactly. Comparisons between two number variables, or a space too large to enumerate,
go to z3 (imported only then).
"""

from __future__ import annotations

import itertools
import operator
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from macoplanner.compiler.symbols import SymbolTable
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema import units as U

ENUMERATION_LIMIT = 50_000

# Formulas: ("const", bool) | ("eq", var, value) | ("cmp", var, op, c)
#           | ("cmp2", var, op, var2, scale, offset)  meaning var op scale*var2 + offset
#           | ("not", f) | ("and", (f, ...)) | ("or", (f, ...))
Formula = tuple
Value = str | bool | float


class Unsupported(Exception):
    """A predicate the decision procedure cannot read (already reported by the type checks)."""


@dataclass(frozen=True)
class Var:
    name: str
    type: str  # enum | bool | number
    values: tuple[str, ...] = ()
    unit: str | None = None
    range: tuple[float, float] | None = None


class Compiler:
    """Spec conditions → formulas over state variables, for one device."""

    def __init__(self, symbols: SymbolTable):
        self.sym = symbols
        self.vars: dict[str, Var] = {}
        self._stack: list[str] = []

    def mode(self, name: str) -> Formula:
        s = self.sym.get(name)
        if s is None or s.kind != "mode" or not isinstance(s.item, M.Mode):
            raise Unsupported(name)
        if name in self._stack:
            raise Unsupported(f"cyclic mode {name}")
        self._stack.append(name)
        try:
            return self.expr(s.item.predicate)
        finally:
            self._stack.pop()

    def expr(self, e: X.Expr) -> Formula:
        if isinstance(e, X.BoolLit):
            return ("const", e.value)
        if isinstance(e, X.Not):
            return ("not", self.expr(e.arg))
        if isinstance(e, X.And):
            return ("and", tuple(self.expr(a) for a in e.args))
        if isinstance(e, X.Or):
            return ("or", tuple(self.expr(a) for a in e.args))
        if isinstance(e, X.Implies):
            return ("or", (("not", self.expr(e.left)), self.expr(e.right)))
        if isinstance(e, X.Ref):
            return self._truth(e.name)
        if isinstance(e, X.Cmp):
            return self._cmp(e)
        raise Unsupported("action pattern")

    def _truth(self, name: str) -> Formula:
        s = self.sym.get(name)
        if s is None:
            raise Unsupported(name)
        if s.kind == "mode":
            return self.mode(name)
        v = self._var(name)
        if v.type != "bool":
            raise Unsupported(name)
        return ("eq", v.name, True)

    def _var(self, name: str) -> Var:
        """The state variable a subject name reads (controls read their setting)."""
        s = self.sym.get(name)
        if s is None or s.domain is None or s.kind not in ("state", "control"):
            raise Unsupported(name)
        var = s.var or name
        vs = self.sym.get(var)
        d = vs.domain if vs is not None and vs.domain is not None else s.domain
        v = Var(var, d.type, d.values, d.unit, d.range)
        self.vars.setdefault(var, v)
        return self.vars[var]

    def _cmp(self, c: X.Cmp) -> Formula:
        left, op, right = c.left, c.op, c.right
        if (not self._subject(left) or self._value_of(left, right)) and self._subject(right):
            left, right, op = right, left, _FLIP[op]
        if not isinstance(left, X.Ref):
            raise Unsupported("constant comparison")
        s = self.sym.get(left.name)
        if s is None:
            raise Unsupported(left.name)
        if s.kind == "mode" or (isinstance(s.item, M.Control) and K.of(s.item.kind).lamp):
            truth = self.mode(left.name) if s.kind == "mode" else self._lit(s.item)
            want = self._truth_value(right)
            f = truth if want else ("not", truth)
            return f if op == "==" else ("not", f) if op == "!=" else _bad(op)
        v = self._var(left.name)
        if v.type in ("enum", "bool"):
            value: Value
            if v.type == "enum" and isinstance(right, X.Ref) and right.name in v.values:
                value = right.name
            elif v.type == "bool" and isinstance(right, X.BoolLit):
                value = right.value
            else:
                raise Unsupported("value")
            f = ("eq", v.name, value)
            return f if op == "==" else ("not", f) if op == "!=" else _bad(op)
        if isinstance(right, X.Quantity):
            return ("cmp", v.name, op, _in_unit(right.value, right.unit, v.unit))
        if isinstance(right, X.Ref):
            rs = self.sym.get(right.name)
            if rs is not None and rs.kind == "parameter" and isinstance(rs.item, M.Parameter):
                p = rs.item
                if p.nominal is None:
                    raise Unsupported("parameter without nominal")
                nominal = _in_unit(p.nominal.value, p.nominal.unit or p.unit, p.unit)
                return ("cmp", v.name, op, _in_unit(nominal, p.unit, v.unit))
            w = self._var(right.name)
            if w.type != "number":
                raise Unsupported("value")
            try:
                scale = U.convert(1.0, w.unit, v.unit) - U.convert(0.0, w.unit, v.unit)
                offset = U.convert(0.0, w.unit, v.unit)
            except U.UnitError as e:
                raise Unsupported("units") from e
            return ("cmp2", v.name, op, w.name, scale, offset)
        raise Unsupported("operand")

    def _subject(self, o: X.Operand) -> bool:
        if not isinstance(o, X.Ref):
            return False
        s = self.sym.get(o.name)
        return s is not None and s.kind in ("state", "control", "mode")

    def _value_of(self, value: X.Operand, subject: X.Operand) -> bool:
        """`STOPPED == engine`: STOPPED is a value of engine here, even if also a mode."""
        if not isinstance(value, X.Ref) or not isinstance(subject, X.Ref):
            return False
        d = self.sym.domain(subject.name)
        return d is not None and d.type == "enum" and value.name in d.values

    def _lit(self, c: M.Item) -> Formula:
        if not isinstance(c, M.Control) or c.lit is None:
            raise Unsupported("LED without lit")
        key = f"led:{c.name}"
        if key in self._stack:
            raise Unsupported("cyclic LED")
        self._stack.append(key)
        try:
            return self.expr(c.lit)
        finally:
            self._stack.pop()

    @staticmethod
    def _truth_value(o: X.Operand) -> bool:
        if isinstance(o, X.BoolLit):
            return o.value
        if isinstance(o, X.Ref) and o.name in ("ON", "OFF"):
            return o.name == "ON"
        raise Unsupported("value")


_FLIP = {"==": "==", "!=": "!=", "<": ">", ">": "<", "<=": ">=", ">=": "<="}


def _bad(op: str) -> Formula:
    raise Unsupported(op)


def _in_unit(value: float, unit: str | None, target: str | None) -> float:
    """`value` in the variable's unit, rounded to 12 significant digits so that constants
    written in different units (293.15 K, 20 degC) cut the number line at the same point."""
    if unit is None or target is None:
        return value
    try:
        return float(f"{U.convert(value, unit, target):.12g}")
    except U.UnitError as e:
        raise Unsupported("units") from e


# ------------------------------------------------------------------ evaluation


_OPS = {"==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
        ">": operator.gt, ">=": operator.ge}


def _cmp_op(a: Any, op: str, b: Any) -> bool:
    return bool(_OPS[op](a, b))


def evaluate(f: Formula, x: dict[str, Any]) -> bool:
    tag = f[0]
    if tag == "const":
        return f[1]
    if tag == "eq":
        return x[f[1]] == f[2]
    if tag == "cmp":
        return _cmp_op(x[f[1]], f[2], f[3])
    if tag == "cmp2":
        return _cmp_op(x[f[1]], f[2], f[4] * x[f[3]] + f[5])
    if tag == "not":
        return not evaluate(f[1], x)
    if tag == "and":
        return all(evaluate(g, x) for g in f[1])
    return any(evaluate(g, x) for g in f[1])


def _walk(f: Formula) -> Iterator[Formula]:
    stack = [f]
    while stack:
        g = stack.pop()
        yield g
        if g[0] == "not":
            stack.append(g[1])
        elif g[0] in ("and", "or"):
            stack.extend(g[1])


def _representatives(v: Var, constants: set[float]) -> list[Value]:
    """One value per region of the number line cut by `constants`, inside the range."""
    if v.type == "bool":
        return [False, True]
    if v.type == "enum":
        return list(v.values)
    cs = sorted(constants)
    lo, hi = v.range if v.range is not None else (None, None)
    points: set[float] = set(cs)
    points.update((a + b) / 2 for a, b in itertools.pairwise(cs))
    if cs:
        points.add(cs[0] - 1 if lo is None else lo)
        points.add(cs[-1] + 1 if hi is None else hi)
    else:
        points.add(0.0 if lo is None else lo)
    return sorted(p for p in points if (lo is None or p >= lo) and (hi is None or p <= hi))


@dataclass
class Analysis:
    """Witnesses: for each overlapping pair of modes, and for a state in no mode."""

    overlaps: dict[tuple[str, str], dict[str, Value]]
    uncovered: dict[str, Value] | None


def analyse(modes: dict[str, Formula], vars: dict[str, Var]) -> Analysis:
    used = sorted({g[1] for f in modes.values() for g in _walk(f) if g[0] in ("eq", "cmp",
                                                                            "cmp2")}
                  | {g[3] for f in modes.values() for g in _walk(f) if g[0] == "cmp2"})
    consts: dict[str, set[float]] = {n: set() for n in used}
    mixed = False
    for f in modes.values():
        for g in _walk(f):
            if g[0] == "cmp":
                consts[g[1]].add(g[3])
            elif g[0] == "cmp2":
                mixed = True
    domains = [_representatives(vars[n], consts[n]) for n in used]
    size = 1
    for d in domains:
        size *= max(1, len(d))
    if mixed or size > ENUMERATION_LIMIT:
        return _analyse_z3(modes, {n: vars[n] for n in used})
    names = list(modes)
    overlaps: dict[tuple[str, str], dict[str, Value]] = {}
    uncovered: dict[str, Value] | None = None
    pairs_total = len(names) * (len(names) - 1) // 2
    for combo in itertools.product(*domains):
        x = dict(zip(used, combo, strict=True))
        holding = [n for n in names if evaluate(modes[n], x)]
        if not holding and uncovered is None:
            uncovered = x
        for a, b in itertools.combinations(holding, 2):
            overlaps.setdefault((a, b), x)
        if uncovered is not None and len(overlaps) == pairs_total:
            break
    return Analysis(overlaps, uncovered)


def _analyse_z3(modes: dict[str, Formula], vars: dict[str, Var]) -> Analysis:
    import z3

    zs: dict[str, Any] = {}
    solver = z3.Solver()
    for n, v in vars.items():
        if v.type == "bool":
            zs[n] = z3.Bool(n)
        elif v.type == "enum":
            zs[n] = z3.Int(n)
            solver.add(zs[n] >= 0, zs[n] < len(v.values))
        else:
            zs[n] = z3.Real(n)
            if v.range is not None:
                solver.add(zs[n] >= v.range[0], zs[n] <= v.range[1])

    def enc(f: Formula) -> Any:
        tag = f[0]
        if tag == "const":
            return z3.BoolVal(f[1])
        if tag == "eq":
            v = vars[f[1]]
            if v.type == "enum":
                return zs[f[1]] == v.values.index(f[2])
            return zs[f[1]] == z3.BoolVal(f[2])
        if tag == "cmp":
            return _OPS[f[2]](zs[f[1]], z3.RealVal(f[3]))
        if tag == "cmp2":
            return _OPS[f[2]](zs[f[1]], z3.RealVal(f[4]) * zs[f[3]] + z3.RealVal(f[5]))
        if tag == "not":
            return z3.Not(enc(f[1]))
        args = [enc(g) for g in f[1]]
        if not args:
            return z3.BoolVal(tag == "and")
        return z3.And(*args) if tag == "and" else z3.Or(*args)

    encoded = {n: enc(f) for n, f in modes.items()}

    def witness(goal: Any) -> dict[str, Value] | None:
        solver.push()
        solver.add(goal)
        try:
            if solver.check() != z3.sat:
                return None
            m = solver.model()
            out: dict[str, Value] = {}
            for n, v in vars.items():
                val = m.eval(zs[n], model_completion=True)
                if v.type == "bool":
                    out[n] = z3.is_true(val)
                elif v.type == "enum":
                    out[n] = v.values[val.as_long()]
                else:
                    out[n] = float(val.as_fraction())
            return out
        finally:
            solver.pop()

    overlaps = {}
    for a, b in itertools.combinations(encoded, 2):
        w = witness(z3.And(encoded[a], encoded[b]))
        if w is not None:
            overlaps[(a, b)] = w
    uncovered = witness(z3.Not(z3.Or(*encoded.values()))) if encoded else None
    return Analysis(overlaps, uncovered)


def show(x: dict[str, Value], vars: dict[str, Var], order: list[str]) -> str:
    """`engine = RUNNING, load = ON, temp_c = 15 degC` in declaration order."""
    def val(n: str, v: Value) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            unit = vars[n].unit
            return X.fmt_number(float(f"{v:.9g}")) + (f" {unit}" if unit else "")
        return str(v)

    rank = {n: i for i, n in enumerate(order)}
    return ", ".join(f"{n} = {val(n, x[n])}" for n in sorted(x, key=lambda n: rank.get(n, 1e9)))
