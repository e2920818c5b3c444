"""plan.json, task.json and state documents: reading, schema validation and name resolution.

Anything wrong with an input document is an `InputError` carrying one `Issue` per problem
(code E100–E105 of `grammar/codes.py`, the JSON path, a did-you-mean where one helps) and
renders as compiler-style diagnostics with `file:line:col` — exit 2, never a traceback and
never a verdict. Steps are normalized into `patterns.Action`s here: targets resolved against
the device's controls, values checked against the control's positions, numbers converted to
the unit of the control's setting, `verify` conditions parsed and lowered.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from macoplanner.compiler.semantics.jsonpos import locate, path_text
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.grammar.diagnostics import Diagnostic, UnusableInput

JsonPath = tuple[str | int, ...]


@dataclass(frozen=True)
class Issue:
    code: str
    message: str
    path: JsonPath = ()
    help: str | None = None
    line: int | None = None  # set for JSON syntax errors (and conditions inside a step)
    column: int | None = None


class InputError(UnusableInput):
    """An input document that cannot be used (exit 2): one `Issue` per problem, located in
    `file` (its `text` gives line and column of each JSON path) once the caller knows it."""

    def __init__(self, issues: list[Issue], file: str | None = None, text: str | None = None):
        self.issues = issues
        self.file = file
        self.text = text
        super().__init__("; ".join(i.message for i in issues))

    def located(self, file: str, text: str | None) -> InputError:
        return InputError(self.issues, self.file or file, self.text if self.text else text)

    @property
    def diagnostics(self) -> list[Diagnostic]:
        out = []
        file = self.file or "<input>"
        for i in self.issues:
            if i.line is not None:
                line, col = i.line, i.column or 1
            elif self.text is not None:
                line, col = locate(self.text, i.path)
            else:
                line, col = 1, 1
            where = f"{path_text(i.path)}: " if i.path else ""
            out.append(Diagnostic(file, line, col, line, col + 1, "error", i.code,
                                  where + i.message, i.help))
        return out

    @property
    def sources(self) -> dict[str, str]:
        return {self.file: self.text} if self.file and self.text else {}


def _guess(word: str, pool: Any) -> str | None:
    from macoplanner.grammar.diagnostics import did_you_mean

    g = did_you_mean(word, list(pool))
    return f"did you mean '{g}'?" if g else None


# ------------------------------------------------------------------ JSON documents


MAX_BYTES = 16 * 2**20  # a plan, state or memory document is small; more is a mistake
MAX_DEPTH = 32  # nesting of objects and arrays; the documents need at most 4 levels


class _Constant:
    """`NaN`, `Infinity` or `-Infinity` in a JSON text (which the standard forbids and Python's
    reader takes anyway): kept as a marker so the walk can report it with its position."""

    def __init__(self, name: str) -> None:
        self.name = name


def read_json(path: str | Path) -> tuple[str, Any]:
    """The text and the value of a JSON file. E100 for an unreadable, empty, invalid, too large
    or too deeply nested one, or one with NaN/Infinity; E101 for a repeated key or a number
    that is not finite (`1e999`): none of them is ever resolved by a guess."""
    p = str(path)
    try:
        if Path(path).stat().st_size > MAX_BYTES:
            raise InputError([Issue("E100", f"{p} is larger than {MAX_BYTES // 2**20} MiB",
                                    (), None, 1, 1)], p)
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError([Issue("E100", f"no such file: {p}")], p) from None
    except (OSError, UnicodeDecodeError) as e:
        reason = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
        raise InputError([Issue("E100", f"cannot read {p}: {reason}")], p) from None
    return text, parse_json(text, p)


def parse_json(text: str, file: str = "<input>") -> Any:
    """`read_json` for a text already read."""
    if not text.strip():
        raise InputError([Issue("E100", "the file is empty (expected a JSON object)", (),
                                None, 1, 1)], file, text)
    repeated: list[bool] = []

    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        out = dict(items)
        if len(out) < len(items):
            repeated.append(True)
        return out

    try:
        obj = json.loads(text, object_pairs_hook=pairs, parse_constant=_Constant)
    except json.JSONDecodeError as e:
        raise InputError([Issue("E100", f"invalid JSON: {e.msg}", (), None, e.lineno,
                                e.colno)], file, text) from None
    except RecursionError:
        raise InputError([Issue("E100", f"invalid JSON: nested deeper than {MAX_DEPTH} levels",
                                (), None, 1, 1)], file, text) from None
    from macoplanner.compiler.semantics.jsonpos import repeated_keys

    issues = [Issue("E101", f"the key '{p[-1]}' is given twice (first at line {first[0]}, "
                    f"column {first[1]})", p, "give each key once", at[0], at[1])
              for p, at, first in (repeated_keys(text) if repeated else ())]
    issues += _hostile_values(obj)
    if issues:
        raise InputError(issues, file, text)
    return obj


def _hostile_values(obj: Any) -> list[Issue]:
    """NaN/Infinity, numbers too large to be finite and nesting beyond `MAX_DEPTH`."""
    out = []
    stack: list[tuple[Any, JsonPath]] = [(obj, ())]
    while stack:
        o, path = stack.pop()
        if isinstance(o, dict | list) and len(path) >= MAX_DEPTH:
            return [Issue("E100", f"invalid JSON: nested deeper than {MAX_DEPTH} levels", path)]
        if isinstance(o, dict):
            stack.extend((v, (*path, k)) for k, v in o.items())
        elif isinstance(o, list):
            stack.extend((v, (*path, i)) for i, v in enumerate(o))
        elif isinstance(o, _Constant):
            out.append(Issue("E100", f"invalid JSON: {o.name} is not a JSON value", path,
                             "give a finite number, or null for an unknown value"))
        elif isinstance(o, float) and not math.isfinite(o):
            out.append(Issue("E101", "the number is too large to be finite", path,
                             "give a finite number, or null for an unknown value"))
    return sorted(out, key=lambda i: str(i.path))


def schema_issues(err: Any, prefix: JsonPath = ()) -> list[Issue]:
    """pydantic's ValidationError → issues with JSON paths and plain-words messages."""
    out = []
    for e in err.errors()[:20]:
        loc = tuple(x for x in e.get("loc", ()) if not (isinstance(x, str) and "[" in x))
        loc = tuple(x for x in loc
                    if x not in ("str", "float", "bool", "int", "constrained-float"))
        kind = e.get("type", "")
        if kind == "extra_forbidden":
            msg = f"unknown key '{loc[-1]}'" if loc else "unknown key"
        elif kind == "missing":
            msg = f"missing key '{loc[-1]}'" if loc else "missing key"
        elif kind == "literal_error":
            got = e.get("input")
            expected = e.get("ctx", {}).get("expected", "")
            msg = f"unknown value {json.dumps(got)} (expected {expected})"
            if isinstance(got, str):
                from macoplanner.ir_schema.expr import PRIMITIVES

                g = _guess(got, PRIMITIVES)
                if g:
                    msg += f"; {g}"
        elif kind == "value_error":
            msg = str(e.get("msg", "")).removeprefix("Value error, ")
        else:
            msg = e.get("msg", "invalid value")
            if "input" in e and kind.endswith("_type"):
                msg += f", got {json.dumps(e['input'])[:40]}"
        out.append(Issue("E101", msg, prefix + loc))
    return out


def load_plan(path: str | Path) -> tuple[Any, str]:
    """Read and validate a plan.json (schema only; names are resolved by `normalize`)."""
    from pydantic import ValidationError

    from macoplanner.ir_schema.plan import Plan

    text, obj = read_json(path)
    if not isinstance(obj, dict):
        raise InputError([Issue("E101", f"a plan is a JSON object, not {_kind(obj)}")],
                         str(path), text)
    try:
        return Plan.model_validate(obj), text
    except ValidationError as e:
        raise InputError(schema_issues(e), str(path), text) from None


def _kind(obj: Any) -> str:
    return {list: "an array", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(obj), "a number")


# ------------------------------------------------------------------ steps


def normalize(linked: LinkedDevice, steps: list[Any], prefix: JsonPath = ("steps",)
              ) -> list[Action]:
    """Plan steps (`ir_schema.plan.PlanStep`) → actions; all problems at once."""
    out: list[Action] = []
    issues: list[Issue] = []
    for i, st in enumerate(steps):
        try:
            out.append(normalize_one(linked, st.action, st.target, st.value, st.unit,
                                     st.condition, st.seconds, (*prefix, i)))
        except InputError as e:
            issues.extend(e.issues)
    if issues:
        raise InputError(issues)
    return out


def normalize_call(linked: LinkedDevice, call: Any, path: JsonPath = ()) -> Action:
    """An IR `ActionCall` (a spec test step, a procedure step) → action."""
    from macoplanner.ir_schema import expr as X

    value: Any = None
    unit = None
    if isinstance(call.value, X.Ref):
        value = call.value.name
    elif isinstance(call.value, X.Quantity):
        value, unit = call.value.value, call.value.unit
    seconds = None
    if call.seconds is not None:
        try:
            seconds = linked.cd.units.convert(call.seconds.value, call.seconds.unit or "s", "s")
        except ValueError as e:
            raise InputError([Issue("E105", f"wait: {e}", path)]) from None
    return normalize_one(linked, call.primitive, call.target, value, unit, call.condition,
                         seconds, path)


def normalize_one(linked: LinkedDevice, prim: str, target: str | None, value: Any,
                  unit: str | None, condition: Any, seconds: float | None,
                  path: JsonPath) -> Action:
    sym = linked.cd.symbols
    if prim == "verify":
        return Action("verify", condition=verify_condition(linked, condition, path))
    if prim == "wait":
        return Action("wait", seconds=float(seconds or 0.0))
    assert target is not None
    c = sym.controls.get(target)
    if c is None:
        raise InputError([Issue("E103", f"unknown control '{target}'", (*path, "target"),
                                _guess(target, sym.controls))])
    if prim == "move_to":
        return Action("move_to", target)
    if prim not in c.actions:
        if not c.actions:
            what = "read-only" if c.readonly else f"{_an(c.kind)} {c.kind}"
            msg = (f"{prim} does not apply to {target}: it is {what} (only move_to and verify "
                   "can refer to it)")
            hint = None
        else:
            msg = f"{prim} does not apply to {target} ({_an(c.kind)} {c.kind})"
            hint = f"use {' or '.join(sorted(c.actions))}"
        raise InputError([Issue("E101", msg, (*path, "action"), hint)])
    if prim == "press":
        return Action("press", target)
    vpath = (*path, "value")
    positions = c.positions or (sym.slots[c.slot].values if c.slot is not None else ())
    # a number rotated on a positional control is the pointer angle it is turned to
    # (docs/spec-language.md, "Angles"): the position whose detent holds it, else that angle
    # itself, which the rollout rejects (between detents, or outside the rotation range)
    numeric = not isinstance(value, str) or _number(value) is not None
    angle = prim == "rotate" and numeric and bool(positions)
    if angle and not c.angles:
        raise InputError([Issue("E105", f"the spec gives no angles for {target}'s positions",
                                vpath, f"use rotate({target}, NAME) with NAME one of "
                                f"{', '.join(positions)}")])
    if (prim == "toggle" or positions) and not angle:
        if unit is not None:
            raise InputError([Issue("E105", f"{target} takes a position, so no unit",
                                    (*path, "unit"))])
        if not isinstance(value, str) or value not in positions:
            shown = json.dumps(value) if not isinstance(value, str) else f"'{value}'"
            listing = ", ".join(positions) or "none"
            raise InputError([Issue("E105", f"{shown} is not a position of {target} "
                                    f"(positions: {listing})", vpath,
                                    _guess(str(value), positions))])
        return Action(prim, target, value)
    if isinstance(value, bool) or not isinstance(value, int | float):
        number = _number(value)
        if number is None:
            raise InputError([Issue("E105", f"rotate({target}) needs a number (with an "
                                    f"optional unit), not {json.dumps(value)}", vpath)])
        value, unit = number[0], unit or number[1]
    slot_unit = c.value_unit(sym.slots)
    try:
        v = finite(linked.cd.units.convert(float(value), unit or c.unit or slot_unit,
                                           slot_unit))
    except ValueError as e:
        raise InputError([Issue("E105", f"rotate({target}): {e}", (*path, "unit"))]) from None
    landed = c.position_at(float(v)) if angle else None
    return Action("rotate", target, landed if landed is not None else float(v))


def finite(v: float) -> float:
    """`v`, or ValueError when it is NaN or infinite (a unit conversion can overflow)."""
    if not math.isfinite(v):
        raise ValueError(f"{v} is not a finite number")
    return v


def _an(word: str) -> str:
    return "an" if word[:1] in "aeiou" else "a"


def _number(value: Any) -> tuple[float, str | None] | None:
    """`"30"` or `"30 Hz"` as (30.0, unit); None for anything else, `"inf s"`, `"nan Hz"` and
    `"1e999 V"` included (Python's `float` reads them, a reading of a panel is never one)."""
    if not isinstance(value, str):
        return None
    parts = value.split()
    try:
        num = float(parts[0]) if parts else None
    except ValueError:
        return None
    if num is None or len(parts) > 2 or not math.isfinite(num):
        return None
    return num, parts[1] if len(parts) == 2 else None


def _clip(text: str, n: int = 60) -> str:
    return text if len(text) <= n else text[:n - 1] + "…"


def verify_condition(linked: LinkedDevice, condition: Any, path: JsonPath) -> str:
    """Parse (if text) and lower a verify condition; register it; return its canonical text."""
    cpath = (*path, "condition")
    if isinstance(condition, str):
        known = linked.cd.verify_table.get(condition)
        if known is not None:  # a canonical one-atom condition: no parser needed
            linked.verify_conds.setdefault(condition, known)
            return condition
        from macoplanner.grammar.diagnostics import SpecError
        from macoplanner.grammar.parser import parse_condition

        try:
            expr = parse_condition(condition)
        except SpecError as e:
            d = e.diagnostics[0]
            raise InputError([Issue("E101", f"the verify condition does not parse: {d.message} "
                                    f"(at column {d.column} of {_clip(json.dumps(condition))})",
                                    cpath, d.help)]) from None
    else:
        expr = condition
    from macoplanner.compiler.semantics.conditions import Lowerer, LowerError
    from macoplanner.ir_schema import expr as X

    text = X.to_text(expr)
    if text not in linked.verify_conds:
        cd = linked.cd
        try:
            lowered = Lowerer(cd.symbols, cd.units).lower(expr)
        except LowerError as e:
            code = "E104" if e.code == "E010" else "E105"
            raise InputError([Issue(code, f"verify condition: {e.message}", cpath,
                                    e.help)]) from None
        linked.verify_conds[text] = lowered
    return text
