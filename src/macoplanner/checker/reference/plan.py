"""The reference verifier's reading of a plan document: the start state x0 and the steps.

Written from docs/formats.md (plan.json) and docs/checker.md: the initial state fills the
device's defaults; a step names a control the device has, with a primitive its kind accepts
and a value that fits (a position, or a number converted to the unit of the variable it
sets). A step a control cannot take is unusable input (exit 2), never a verdict.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from macoplanner.checker.reference.model import Act, Model, State, Value, convert
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema.plan import Plan, PlanStep, Scalar

Parse = Callable[[str], X.Expr]  # a condition's text → its IR tree; raises if it does not parse


class RefInputError(Exception):
    """The plan cannot be used (unknown names, values that do not fit)."""


class Unknown(Exception):
    """The start state has a value the document leaves unknown: outside this reading, which
    knows no unknown values (the fuzz report counts such plans apart, never as agreement).
    `facts`: the facts declared without a default that the document left out (each value
    they may take is a state this reading can judge); empty where an observation is why."""

    def __init__(self, message: str, facts: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.facts = facts


def read_plan(m: Model, plan: Plan | dict[str, Any], parse: Parse
              ) -> tuple[State, list[Act]]:
    from pydantic import ValidationError

    try:
        doc = plan if isinstance(plan, Plan) else Plan.model_validate(plan)
    except ValidationError as e:
        raise RefInputError(str(e)) from None
    if doc.device != m.device.name:
        raise RefInputError(f"the plan is for {doc.device}")
    x = m.defaults()
    given: set[str] = set()
    seen: list[tuple[str, bool]] = []  # (LED, observed lit)
    for name, v in doc.initial_state.items():
        c = m.controls.get(name)
        if c is not None and K.of(c.kind).lamp:
            if v not in ("ON", "OFF", True, False) or c.lit is None:
                raise RefInputError(f"initial state: {name} is observed as {v!r}")
            seen.append((name, v in ("ON", True)))
            continue
        var = m.setting(name)
        if var is None or v is None:
            raise RefInputError(f"initial state: {name} is not a variable with a value")
        value = _value(m, var, v)
        if var in given and x[var] != value:  # `LOAD_SWITCH` and `load`: never by key order
            raise RefInputError(f"initial state: {var} is given twice, with different values")
        x[var] = value
        given.add(var)
    _observe(m, x, given, seen)
    loose = sorted(n for n, v in x.items() if v is None)
    if loose:  # a fact declared `= unknown` that neither the plan nor an LED gave
        raise Unknown(f"{', '.join(loose)} declared without a default and not given",
                      tuple(loose))
    return x, [_act(m, s, parse) for s in doc.steps]


def _observe(m: Model, x: State, given: set[str], seen: list[tuple[str, bool]]) -> None:
    """Observed LEDs (docs/checker.md, "Abs()"): each fixes the variables its `lit` condition
    pins down that the document did not give; then each must agree with the state. One that
    does not, while the values given leave its condition open, leaves the variables nobody
    gave unknown — which this reading, having no unknowns, does not follow (`Unknown`); one
    that the values given refute on their own is a document contradicting itself: bad input.
    A condition over a fact nobody gave is no disagreement (the fact stays unknown)."""
    for led, lit in seen:
        for var, value in pinned(m, m.controls[led].lit, lit):
            if var not in given:
                x[var] = value
    only_given: State = {k: (v if k in given else None) for k, v in x.items()}
    for led, lit in seen:
        cond = m.controls[led].lit
        assert cond is not None
        if holds3(m, cond, x) in (None, lit):
            continue
        if holds3(m, cond, only_given) is None:
            loose = sorted(v for v in reads(m, cond) if v not in given)
            raise Unknown(f"{led} observed {'lit' if lit else 'dark'} leaves "
                          f"{', '.join(loose)} unknown")
        raise RefInputError(f"initial state: {led} is observed {'lit' if lit else 'dark'}, "
                            "but the values given say otherwise")


def holds3(m: Model, e: X.Expr, x: State) -> bool | None:
    """Kleene's three-valued truth of a start-state condition where a value may be missing
    (None): a connective whose known operands decide it is decided, any other reading of a
    missing value is None."""
    if isinstance(e, X.Not):
        v = holds3(m, e.arg, x)
        return None if v is None else not v
    if isinstance(e, X.Implies):
        left, right = holds3(m, e.left, x), holds3(m, e.right, x)
        if left is False or right is True:
            return True
        return None if left is None or right is None else False
    if isinstance(e, X.And | X.Or):
        decisive = isinstance(e, X.Or)
        out: bool | None = not decisive
        for a in e.args:
            v = holds3(m, a, x)
            if v is decisive:
                return decisive
            if v is None:
                out = None
        return out
    if isinstance(e, X.Ref) and e.name in m.modes:
        return holds3(m, m.modes[e.name], x)
    if any(x.get(v) is None for v in reads(m, e)):
        return None
    return m.holds(e, x)


def pinned(m: Model, e: X.Expr | None, holds: bool) -> list[tuple[str, Value]]:
    """The variable = value pairs that `e` having truth value `holds` forces by itself: the
    equalities (and bare booleans) of what is then a conjunction."""
    if isinstance(e, X.Not):
        return pinned(m, e.arg, not holds)
    if isinstance(e, X.And) and holds or isinstance(e, X.Or) and not holds:
        return [p for a in e.args for p in pinned(m, a, holds)]
    if isinstance(e, X.Implies) and not holds:
        return pinned(m, e.left, True) + pinned(m, e.right, False)
    if isinstance(e, X.Ref):
        if e.name in m.modes:
            return pinned(m, m.modes[e.name], holds)
        var = m.setting(e.name)
        return [(var, holds)] if var is not None and m.vars[var].type == "bool" else []
    if isinstance(e, X.Cmp) and (e.op == "==") == holds and e.op in ("==", "!="):
        var = m.setting(e.left.name) if isinstance(e.left, X.Ref) else None
        if var is None:
            return []
        info = m.vars[var]
        if info.type == "enum" and isinstance(e.right, X.Ref) and e.right.name in info.values:
            return [(var, e.right.name)]
        if info.type == "bool" and isinstance(e.right, X.BoolLit):
            return [(var, e.right.value)]
        if (info.type == "number" and isinstance(e.right, X.Quantity)
                and e.right.unit in (None, info.unit)):  # no conversion: the value as written
            return [(var, float(e.right.value))]
    return []


def reads(m: Model, e: X.Expr | None) -> set[str]:
    """The variables a condition reads (through modes too)."""
    out: set[str] = set()
    for a in X.atoms_of(e) if e is not None else ():
        if isinstance(a, X.Ref) and a.name in m.modes:  # a mode used alone: its predicate
            out |= reads(m, m.modes[a.name])
            continue
        for o in (a.left, a.right) if isinstance(a, X.Cmp) else (a,):
            var = m.setting(o.name) if isinstance(o, X.Ref) else None
            if var is not None:  # (a value such as STOPPED is no variable, even if a mode)
                out.add(var)
    return out


def _value(m: Model, var: str, v: Scalar) -> Value:
    """A start-state value of `var`: one of its enum values, a boolean, or a number (with an
    optional unit) inside its range."""
    info = m.vars[var]
    if info.type == "enum":
        if not isinstance(v, str) or v not in info.values:
            raise RefInputError(f"{v!r} is not a value of {var}")
        return v
    if info.type == "bool":
        if not isinstance(v, bool):
            raise RefInputError(f"{var} is a boolean")
        return v
    num = _number(v)
    if num is None:
        raise RefInputError(f"{var} is a number")
    try:
        value = convert(num[0], num[1] or info.unit, info.unit)
    except ValueError as e:
        raise RefInputError(str(e)) from None
    if info.range is not None and not info.range[0] <= value <= info.range[1]:
        raise RefInputError(f"{var} = {value} is outside its range")
    return value


def _act(m: Model, s: PlanStep, parse: Parse) -> Act:
    if s.action == "wait":
        return Act("wait", seconds=float(s.seconds or 0.0))
    if s.action == "verify":
        return Act("verify", condition=_condition(m, s.condition or "", parse))
    c = m.controls.get(s.target or "")
    if c is None:
        raise RefInputError(f"unknown control {s.target}")
    if s.action == "move_to":
        return Act("move_to", c.name)
    kind = K.of(c.kind)  # an unknown kind is NO_KIND: passive, it accepts nothing
    allowed = s.action in kind.actions or (s.action == "rotate"
                                            and c.geometry.rotation is not None)
    if kind.passive or c.readonly or not allowed:
        raise RefInputError(f"{s.action} does not apply to {c.name}")
    if s.action == "press":
        return Act("press", c.name)
    positions = m.positions(c)
    # a number rotated on a positional control is the pointer angle it is turned to
    # (docs/spec-language.md, "Angles"): the position it lands on, else the angle, which the
    # verifier rejects; without angles in the spec the number is refused
    angle = (s.action == "rotate" and bool(positions)
             and not (isinstance(s.value, str) and _number(s.value) is None))
    if angle and (c.angles is None or not c.positions):
        raise RefInputError(f"the spec gives no angles for {c.name}'s positions")
    if (s.action == "toggle" or positions) and not angle:
        if s.unit is not None or not isinstance(s.value, str) or s.value not in positions:
            raise RefInputError(f"{s.value!r} is not a position of {c.name}")
        return Act(s.action, c.name, s.value)
    num = _number(s.value)
    if num is None:
        raise RefInputError(f"rotate({c.name}) needs a number")
    unit = m.value_unit(c)
    try:
        value = convert(num[0], s.unit or num[1] or c.unit or unit, unit)
    except ValueError as e:
        raise RefInputError(str(e)) from None
    landed = m.pointer(c, value)[0] if angle else None
    if landed is not None:
        return Act("rotate", c.name, landed)
    return Act("rotate", c.name, value, unit)


def _condition(m: Model, text: str, parse: Parse) -> X.Expr:
    """A verify condition that parses and names only things the device has."""
    try:
        e = parse(text)
    except Exception as err:  # the handed-in parser's syntax errors: the input is unusable
        raise RefInputError(f"verify condition: {err}") from None
    for a in X.atoms_of(e):
        for o in (a.left, a.right) if isinstance(a, X.Cmp) else (a,):
            if isinstance(o, X.Ref) and not _known(m, o.name):
                raise RefInputError(f"verify condition: unknown name {o.name}")
    return e


def _known(m: Model, name: str) -> bool:
    return (name in m.vars or name in m.controls or name in m.modes or name in m.params
            or name in ("ON", "OFF")
            or any(name in v.values for v in m.vars.values())
            or any(name in c.positions for c in m.controls.values()))


def _number(v: Scalar | None) -> tuple[float, str | None] | None:
    """`30`, `30.5`, `"30"`, `"30 Hz"` as (30.0, unit)."""
    if isinstance(v, bool):
        return None
    if isinstance(v, int | float):
        return float(v), None
    if not isinstance(v, str):
        return None
    parts = v.split()
    if not 1 <= len(parts) <= 2:
        return None
    try:
        return float(parts[0]), parts[1] if len(parts) == 2 else None
    except ValueError:
        return None
