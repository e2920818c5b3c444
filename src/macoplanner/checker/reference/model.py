"""The reference verifier's reading of a device: names, values, limits, conditions, patterns.

Written from docs/spec-language.md against the IR only (no symbol table, no lowered trees, no
unit tables of the checker): a state is a dict from variable name to value (enum values as
names, booleans, numbers as floats in the variable's declared unit), and every condition is
evaluated by walking its expression tree, converting quantities with `ir_schema.units` (pint)
at the moment they are compared.

* A control with `bind VAR` (or a display `shows VAR`) reads VAR; a positional control or a
  knob without one has its own state named after it (default: `default`, else its first
  position; a knob: its lower bound).
* An LED compares with ON/OFF and is ON exactly when its `lit` condition holds (never without
  one); a mode is its predicate, compared with true/false or used alone.
* A parameter name stands for its nominal value; a plain number takes the unit of what it is
  compared with or assigned to.
* Every number a variable takes must lie in its range, in the range of a knob bound to it (in
  the variable's unit) and in the interval, widened by the tolerance, of every parameter `for`
  it: the limits, each reported under its own name.
* An action pattern holds at a step whose action matches it: same primitive, target by name,
  `*` (any control) or `any KIND`, value by position, `*`, or number after unit conversion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema import units as U

Value = str | bool | float
State = dict[str, Value]  # variable name -> enum value name, boolean, or number in its unit
Operand = X.Quantity | X.Ref | X.BoolLit | X.ParamRef


class RefError(Exception):
    """The reference cannot evaluate something (a spec lint would reject)."""


@dataclass(frozen=True)
class Var:
    name: str
    type: str  # enum | bool | number
    values: tuple[str, ...]
    unit: str | None
    range: tuple[float, float] | None
    default: Value | None


@dataclass(frozen=True)
class Act:
    """One plan step as the reference reads it. `value` is a position name, or a number in
    `unit` (the unit it was written in, else the control's)."""

    primitive: str
    target: str | None = None
    value: str | float | None = None
    unit: str | None = None
    seconds: float | None = None
    condition: X.Expr | None = None  # verify: the parsed expression


def convert(value: float, src: str | None, dst: str | None, delta: bool = False) -> float:
    """pint conversion; a plain number (no unit on one side) is taken as is."""
    if src is None or dst is None or src == dst:
        return float(value)
    return U.convert(float(value), src, dst, delta=delta)


def close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


class Model:
    """The names of one device and what they mean."""

    def __init__(self, device: M.Device) -> None:
        self.device = device
        self.controls = {c.name: c for c in device.controls}
        self.modes = {m.name: m.predicate for m in device.modes}
        self.params = {p.name: p for p in device.parameters}
        self.vars: dict[str, Var] = {}
        for s in device.states:
            self.vars[s.name] = Var(s.name, s.type, tuple(s.values), s.unit,
                                    tuple(s.range) if s.range else None, self._default(s))
        for c in device.controls:
            if c.bind or c.shows or K.of(c.kind).lamp or c.name in self.vars:
                continue
            if c.positions:
                d = c.default or c.positions[0]
                self.vars[c.name] = Var(c.name, "enum", tuple(c.positions), None, None, d)
            elif c.range is not None:
                self.vars[c.name] = Var(c.name, "number", (), c.unit, tuple(c.range),
                                        float(c.range[0]))

    @staticmethod
    def _default(s: M.StateVar) -> Value | None:
        d = s.default
        if s.unknown_default:  # no default: only the plan's initial state can give it
            return None
        if s.type == "enum":
            return d.name if isinstance(d, X.Ref) else (s.values[0] if s.values else None)
        if s.type == "bool":
            return d.value if isinstance(d, X.BoolLit) else False
        if isinstance(d, X.Quantity):
            return convert(d.value, d.unit, s.unit)
        return float(s.range[0]) if s.range else 0.0

    def defaults(self) -> State:
        return {n: v.default for n, v in self.vars.items()}

    def setting(self, name: str) -> str | None:
        """The variable a name reads or sets: itself, a control's binding, shown variable or
        own state; None for LEDs, buttons and the like."""
        if name in self.vars:
            return name
        c = self.controls.get(name)
        if c is None:
            return None
        v = c.bind or c.shows or (c.name if c.name in self.vars else None)
        return v if v in self.vars else None

    def positions(self, c: M.Control) -> tuple[str, ...]:
        if c.positions:
            return tuple(c.positions)
        v = self.setting(c.name)
        return self.vars[v].values if v is not None and self.vars[v].type == "enum" else ()

    def value_unit(self, c: M.Control) -> str | None:
        """The unit of a number given to the control: its numeric variable's (`$value` is
        "the step's value converted to the variable's unit"), else its rotation's (an angle
        turned)."""
        v = self.setting(c.name)
        if v is not None and self.vars[v].type == "number":
            return self.vars[v].unit
        if c.angles is not None and c.positions:
            return c.angles.unit
        return c.geometry.rotation_unit if c.geometry.rotation is not None else None

    def pointer(self, c: M.Control, angle: float) -> tuple[str | None, str | None]:
        """Where a pointer turned to `angle` (in `value_unit(c)`) rests on a positional control
        with angles: (the position whose detent holds it, None), else (None, the violated
        rule): `rotation:C` outside the rotation range (or the detents' span), `detent:C`
        between two detents."""
        a = c.angles
        assert a is not None
        for name, at in a.pairs:  # "exactly" means to 1e-9 of the unit (of the angle, if larger)
            if abs(angle - at) <= a.tolerance + 1e-9 * max(1.0, abs(at)):
                return name, None
        g = c.geometry
        if g.rotation is not None:
            lo, hi = (convert(b, g.rotation_unit, a.unit) for b in g.rotation)
        else:
            lo = min(a.angles) - a.tolerance
            hi = max(a.angles) + a.tolerance
        eps = 1e-9 * max(1.0, abs(lo), abs(hi))
        inside = lo - eps <= angle <= hi + eps
        return None, f"{'detent' if inside else 'rotation'}:{c.name}"

    def limits(self, var: str) -> list[tuple[str, float, float]]:
        """(name reported, low, high) of every limit on the numeric variable `var`, in its
        unit: its range, a bound knob's range where it differs, each parameter for it."""
        info = self.vars[var]
        out: list[tuple[str, float, float]] = []
        if info.range is not None:
            out.append((var, info.range[0], info.range[1]))
        for c in self.device.controls:
            if c.range is None or c.name == var or self.setting(c.name) != var:
                continue
            lo, hi = (convert(b, c.unit or info.unit, info.unit) for b in c.range)
            if info.range != (lo, hi):
                out.append((c.name, lo, hi))
        for p in self.device.parameters:
            if p.applies_to is None or self.setting(p.applies_to) != var:
                continue
            unit = p.unit or info.unit
            tol = 0.0
            if p.tolerance is not None:
                tol = convert(p.tolerance.value, p.tolerance.unit or unit, unit, delta=True)
            lo, hi = (convert(b, unit, info.unit) for b in (p.interval[0] - tol,
                                                            p.interval[1] + tol))
            out.append((p.name, min(lo, hi), max(lo, hi)))
        return out

    # -------------------------------------------------------------- conditions

    def holds(self, e: X.Expr, x: State, act: Act | None = None) -> bool:
        """Whether `e` holds in state x with the step's action `act` (None: no action, as at
        the terminal position or for an automatic transition)."""
        if isinstance(e, X.BoolLit):
            return e.value
        if isinstance(e, X.Not):
            return not self.holds(e.arg, x, act)
        if isinstance(e, X.And):
            return all(self.holds(a, x, act) for a in e.args)
        if isinstance(e, X.Or):
            return any(self.holds(a, x, act) for a in e.args)
        if isinstance(e, X.Implies):
            return (not self.holds(e.left, x, act)) or self.holds(e.right, x, act)
        if isinstance(e, X.Pattern):
            return act is not None and self.matches(e, act)
        if isinstance(e, X.Ref):
            return self._truth(e.name, x, act)
        if isinstance(e, X.Cmp):
            return self._compare(e, x, act)
        raise RefError(f"not a condition: {e!r}")

    def _truth(self, name: str, x: State, act: Act | None) -> bool:
        if name in self.modes:
            return self.holds(self.modes[name], x, act)
        c = self.controls.get(name)
        if c is not None and K.of(c.kind).lamp:
            return c.lit is not None and self.holds(c.lit, x, act)
        v = self.setting(name)
        if v is not None and self.vars[v].type == "bool":
            return x[v] is True
        raise RefError(f"{name} is not a condition")

    def _compare(self, e: X.Cmp, x: State, act: Act | None) -> bool:
        left, right = self.operand(e.left, x, act, e.right), self.operand(e.right, x, act, e.left)
        op = e.op
        lk, lv, lu = left
        rk, rv, ru = right
        if lk == "number" or rk == "number":
            if lk != "number" or rk != "number":
                raise RefError(f"cannot compare {X.to_text(e)}")
            if self._reads_state(e.right) and not self._reads_state(e.left):
                return _numbers(op, convert(lv, lu, ru), rv)  # the constant takes the unit
            return _numbers(op, lv, convert(rv, ru, lu))
        if op not in ("==", "!="):
            raise RefError(f"'{op}' needs numbers: {X.to_text(e)}")
        return (lv == rv) == (op == "==")

    def _reads_state(self, o: Operand) -> bool:
        return isinstance(o, X.Ref) and self.setting(o.name) is not None

    def operand(self, o: Operand, x: State, act: Act | None, other: Operand | None = None
                ) -> tuple[str, Value, str | None]:
        """(kind, value, unit): kind number | name | bool."""
        if isinstance(o, X.Quantity):
            return "number", float(o.value), o.unit
        if isinstance(o, X.BoolLit):
            return "bool", o.value, None
        if isinstance(o, X.ParamRef):
            return self._argument(o.name, act)
        if not isinstance(o, X.Ref):
            raise RefError(f"not an operand: {o!r}")
        name = o.name
        if self._is_value_of(name, other):
            return "name", name, None
        v = self.setting(name)
        if v is not None:
            var = self.vars[v]
            kind = {"enum": "name", "bool": "bool", "number": "number"}[var.type]
            return kind, x[v], var.unit
        c = self.controls.get(name)
        if c is not None and K.of(c.kind).lamp:
            lit = c.lit is not None and self.holds(c.lit, x, act)
            return "name", "ON" if lit else "OFF", None
        if name in self.modes:
            return "bool", self.holds(self.modes[name], x, act), None
        p = self.params.get(name)
        if p is not None and p.nominal is not None:
            return "number", float(p.nominal.value), p.nominal.unit or p.unit
        return "name", name, None  # an enum value or position

    def _is_value_of(self, name: str, other: Operand | None) -> bool:
        """`STOPPED` in `engine == STOPPED` is engine's value, even if a mode is so named."""
        if not isinstance(other, X.Ref):
            return False
        v = self.setting(other.name)
        if v is not None and self.vars[v].type == "enum":
            return name in self.vars[v].values
        c = self.controls.get(other.name)
        return c is not None and K.of(c.kind).lamp and name in ("ON", "OFF")

    def _argument(self, name: str, act: Act | None) -> tuple[str, Value, str | None]:
        if act is None:
            raise RefError(f"{name} outside an action")
        if name == "$seconds":
            return "number", float(act.seconds or 0.0), "s"
        if name == "$value":
            if isinstance(act.value, str):
                return "name", act.value, None
            return "number", float(act.value or 0.0), act.unit
        raise RefError(f"unknown argument {name}")

    # -------------------------------------------------------------- patterns

    def matches(self, p: X.Pattern, a: Act) -> bool:
        """Toggling and rotating to a position are the same setting: either pattern matches."""
        setting = {"toggle", "rotate"}
        same_setting = {p.primitive, a.primitive} <= setting and isinstance(a.value, str)
        if p.primitive != a.primitive and not same_setting:
            return False
        t = p.target
        if isinstance(t, X.TargetName) and a.target != t.name:
            return False
        if isinstance(t, X.TargetAny) and a.target is None:
            return False
        if isinstance(t, X.TargetKind):
            c = self.controls.get(a.target or "")
            if c is None or c.kind != t.control_kind:
                return False
        v = p.value
        if v is None or isinstance(v, X.Wildcard):
            return True
        if isinstance(v, X.Ref):
            return a.value == v.name
        c = self.controls.get(a.target or "")
        if isinstance(a.value, str) and c is not None and c.angles is not None:
            # an angle in a pattern means the position it points at, as a step's angle does
            try:
                want = convert(v.value, v.unit, self.value_unit(c))
            except U.UnitError:
                return False
            return self.pointer(c, want)[0] == a.value
        if not isinstance(a.value, float | int) or isinstance(a.value, bool):
            return False
        try:
            want = convert(v.value, v.unit, a.unit)
        except U.UnitError:
            return False
        return close(want, float(a.value))


def _numbers(op: str, a: float, b: float) -> bool:
    return {"==": a == b, "!=": a != b, "<": a < b, "<=": a <= b, ">": a > b,
            ">=": a >= b}[op]
