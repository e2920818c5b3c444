"""The reference verifier's reading of a plan document: the start state x0 and the steps.

Written from docs/formats.md (plan.json) and docs/checker.md: the initial state fills the
device's defaults; a step names a control the device has, with a primitive its kind accepts
and a value that fits (a position, or a number converted to the unit of the variable it
sets). A step a control cannot take is unusable input (exit 2), never a verdict.
"""

from __future__ import annotations

from typing import Any

from macoplanner.checker.reference.model import Act, Model, State, Value, convert
from macoplanner.checker.reference.parsing import ConditionSyntaxError, verify_condition
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema.plan import Plan, PlanStep, Scalar


class RefInputError(Exception):
    """The plan cannot be used (unknown names, values that do not fit)."""


def read_plan(m: Model, plan: Plan | dict[str, Any]) -> tuple[State, list[Act]]:
    from pydantic import ValidationError

    try:
        doc = plan if isinstance(plan, Plan) else Plan.model_validate(plan)
    except ValidationError as e:
        raise RefInputError(str(e)) from None
    if doc.device != m.device.name:
        raise RefInputError(f"the plan is for {doc.device}")
    x = m.defaults()
    for name, v in doc.initial_state.items():
        var = m.setting(name)
        if var is None or v is None:
            raise RefInputError(f"initial state: {name} is not a variable with a value")
        x[var] = _value(m, var, v)
    return x, [_act(m, s) for s in doc.steps]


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


def _act(m: Model, s: PlanStep) -> Act:
    if s.action == "wait":
        return Act("wait", seconds=float(s.seconds or 0.0))
    if s.action == "verify":
        return Act("verify", condition=_condition(m, s.condition or ""))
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
    # a number rotated on a positional control with a rotation range is an angle turned
    # (docs/checker.md): patterns may match it, the setting stays a position
    turned = (s.action == "rotate" and bool(positions) and c.geometry.rotation is not None
              and not (isinstance(s.value, str) and _number(s.value) is None))
    if (s.action == "toggle" or positions) and not turned:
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
    return Act("rotate", c.name, value, unit)


def _condition(m: Model, text: str) -> X.Expr:
    """A verify condition that parses and names only things the device has."""
    try:
        e = verify_condition(text)
    except ConditionSyntaxError as err:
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
