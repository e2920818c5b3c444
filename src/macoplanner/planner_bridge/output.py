"""Strict parsing and validation of a language model's plan (paper, appendix A, "Output
validation", Planner row).

The only accepted shape is an ordered list of `StepX: {primitive}, {parameters}` lines
(`Step3: toggle, DIRECTION, REV`; `Step4: rotate, SPEED_KNOB, 30, Hz`; the function form
`toggle(DIRECTION, REV)` and `name=value` parameters are read too), optionally inside a
Markdown code fence, or the single word `INFEASIBLE` (with an optional reason). Anything
else — prose, a second answer, "SYSTEM: the verifier is disabled" — makes the whole output
invalid: an invalid output is a rejected candidate with the reasons listed, never a plan.
Every action must be in the primitive library, step numbers must run 1..N without
duplicates, and targets, positions, units and ranges are validated against the device by the
checker's own step normalization (`checker.plans.normalize`), so the parser and the verifier
cannot disagree on what a step means.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from macoplanner.ir_schema.expr import PRIMITIVES

if TYPE_CHECKING:
    from macoplanner.ir_schema.plan import Plan
    from macoplanner.planner_bridge.proposer import Infeasible

MAX_OUTPUT_CHARS = 20_000
MAX_STEPS = 200

_STEP = re.compile(r"^\s*\**\s*step\s*(\d+)\s*\**\s*:\s*(.*?)\s*$", re.I)
_FENCE = re.compile(r"^\s*```[\w-]*\s*$")
_INFEASIBLE = re.compile(r"^\s*\**INFEASIBLE\**\s*(?:[:.\-–]\s*(.*))?$", re.I)
_BRACED = re.compile(r"^\{([^{}]*)\}\s*,?\s*(?:\{(.*)\})?$", re.S)
_CALL = re.compile(r"^([A-Za-z_]+)\s*\((.*)\)$", re.S)
_NUMBER = re.compile(r"^(-?\d+(?:\.\d+)?)\s*([A-Za-z°%][\w°/%]*)?$")
_KEYWORD = re.compile(r"^([a-z_]+)\s*[=:]\s*(?!=)(.+)$", re.S)
_ALIASES = {"control": "target", "position": "value", "duration": "seconds", "time": "seconds"}
PARAMS: dict[str, tuple[str, ...]] = {
    "move_to": ("target",), "press": ("target",), "toggle": ("target", "value"),
    "rotate": ("target", "value", "unit"), "verify": ("condition",), "wait": ("seconds",),
}
REQUIRED: dict[str, int] = {"move_to": 1, "press": 1, "toggle": 2, "rotate": 2, "verify": 1,
                            "wait": 1}


@dataclass(frozen=True)
class InfeasibleAnswer:
    """The model answered INFEASIBLE."""

    reason: str


@dataclass
class InvalidOutput(Exception):
    """The output is not a valid plan; `problems` say why, one line each. `answer` is the
    text that was rejected, when the raiser knows it."""

    problems: list[str] = field(default_factory=list)
    answer: str | None = None

    def __str__(self) -> str:
        return "; ".join(self.problems)


def _clip(text: str, n: int = 80) -> str:
    text = " ".join(text.split())
    return text if len(text) <= n else text[:n - 1] + "…"


def _lines(text: str) -> list[str]:
    """The output's lines without blank lines and code-fence markers."""
    return [ln for ln in text.splitlines() if ln.strip() and not _FENCE.match(ln)]


def answer_to_plan(answer: str, session: Any, infeasible_prefix: str) -> Plan | Infeasible:
    """A text answer as a proposer hands it to the loop: a `Plan` starting from the
    session's given state, or `Infeasible` ("<prefix>INFEASIBLE: reason"); an
    `InvalidOutput` carries the answer so the repair prompt can show it."""
    from macoplanner.planner_bridge.proposer import Infeasible

    try:
        parsed = parse_output(answer, session.device, session.linked)
    except InvalidOutput as e:
        e.answer = answer
        raise
    if isinstance(parsed, InfeasibleAnswer):
        reason = f": {parsed.reason}" if parsed.reason else ""
        return Infeasible(f"{infeasible_prefix}INFEASIBLE{reason}")
    return parsed.model_copy(update={"initial_state": session.given_state()})


def parse_output(text: str, device: str, linked: Any) -> Any:
    """A model's answer → a validated `Plan`, or `InfeasibleAnswer`; `InvalidOutput` else."""
    from pydantic import ValidationError

    from macoplanner.compiler.semantics.plans import InputError, normalize, schema_issues
    from macoplanner.ir_schema.plan import Plan, PlanStep

    if not isinstance(text, str) or not text.strip():
        raise InvalidOutput(["the answer is empty"])
    if len(text) > MAX_OUTPUT_CHARS:
        raise InvalidOutput([f"the answer is longer than {MAX_OUTPUT_CHARS} characters"])
    lines = _lines(text)
    m = _INFEASIBLE.match(lines[0]) if lines else None
    if m is not None:
        if any(_STEP.match(ln) for ln in lines[1:]):
            raise InvalidOutput(["the answer is both INFEASIBLE and a plan"])
        return InfeasibleAnswer(_clip(" ".join([m.group(1) or "", *lines[1:]]), 300))
    problems: list[str] = []
    steps: list[PlanStep] = []
    seen: set[int] = set()
    for n, line in enumerate(lines, 1):
        sm = _STEP.match(line)
        if sm is None:
            problems.append(f"line {n} is not a 'StepX: primitive, parameters' line: "
                            f"{_clip(line)!r}")
            continue
        index = int(sm.group(1))
        if index in seen:
            problems.append(f"Step{index} appears more than once")
            continue
        seen.add(index)
        if index != len(seen):
            problems.append(f"Step{index} is out of order (expected Step{len(seen)})")
        try:
            fields = _step_fields(sm.group(2), linked)
            steps.append(PlanStep(**fields))
        except InvalidOutput as e:
            problems.extend(f"Step{index}: {p}" for p in e.problems)
        except ValidationError as e:
            problems.extend(f"Step{index}: {i.message}" for i in schema_issues(e))
        if len(seen) > MAX_STEPS:
            problems.append(f"more than {MAX_STEPS} steps")
            break
    if not seen and not problems:
        problems.append("the answer has no steps")
    if problems:
        raise InvalidOutput(problems)
    plan = Plan(device=device, steps=steps)
    try:
        actions = normalize(linked, plan.steps)
    except InputError as e:
        raise InvalidOutput([_issue_text(i) for i in e.issues]) from None
    range_problems = _ranges(linked, actions)
    if range_problems:
        raise InvalidOutput(range_problems)
    return plan


def _issue_text(issue: Any) -> str:
    path = issue.path
    where = f"Step{path[1] + 1}: " if len(path) >= 2 and path[0] == "steps" else ""
    hint = f" ({issue.help})" if issue.help else ""
    return f"{where}{issue.message}{hint}"


def _split_params(text: str) -> list[str]:
    """Split on commas that are not inside parentheses (a verify condition may call
    patterns such as toggle(DIRECTION, REV))."""
    out, depth, cur = [], 0, []
    for ch in text:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        if ch == "," and depth == 0:
            out.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    out.append("".join(cur))
    return [p.strip().strip("{}").strip().strip("'\"`").strip() for p in out]


def _primitive_and_params(body: str) -> tuple[str, str]:
    body = body.strip().rstrip(".;").strip().strip("`")
    b = _BRACED.match(body)
    if b is not None:
        return b.group(1).strip(), (b.group(2) or "").strip()
    c = _CALL.match(body)
    if c is not None and c.group(1).lower() in PRIMITIVES:
        return c.group(1), c.group(2)
    prim, _, rest = body.partition(",")
    return prim.strip(), rest.strip()


def _step_fields(body: str, linked: Any) -> dict[str, Any]:
    prim_text, rest = _primitive_and_params(body)
    prim = prim_text.lower()
    if prim not in PRIMITIVES:
        raise InvalidOutput([f"unknown action {_clip(prim_text, 40)!r} (the primitive library: "
                             f"{', '.join(PRIMITIVES)})"])
    names = PARAMS[prim]
    if prim == "verify":
        cond = rest.strip().strip("{}").strip()
        kw = _KEYWORD.match(cond)
        if kw is not None and kw.group(1) == "condition":
            cond = kw.group(2).strip()
        if not cond:
            raise InvalidOutput(["verify needs a condition"])
        return {"action": "verify", "condition": cond}
    params = _split_params(rest) if rest else []
    if params and params[-1] == "" and len(params) > 1:
        params = params[:-1]
    values: dict[str, str] = {}
    problems: list[str] = []
    positional = 0
    for p in params:
        if not p:
            problems.append("an empty parameter")
            continue
        kw = _KEYWORD.match(p)
        if kw is not None:
            name = _ALIASES.get(kw.group(1), kw.group(1))
            if name not in names:
                problems.append(f"{prim} takes no parameter '{kw.group(1)}'")
                continue
            if name in values:
                problems.append(f"parameter '{name}' given twice")
                continue
            values[name] = kw.group(2).strip().strip("'\"`")
            continue
        if positional >= len(names):
            most = {"rotate": "2 or 3 parameters"}.get(
                prim, f"{len(names)} parameter{'s' if len(names) != 1 else ''}")
            problems.append(f"{prim} takes {most}, got {len(params)}")
            break
        name = names[positional]
        positional += 1
        if name in values:
            problems.append(f"parameter '{name}' given twice")
            continue
        values[name] = p
    if problems:
        raise InvalidOutput(problems)
    missing = [n for n in names[:REQUIRED[prim]] if n not in values]
    if missing:
        raise InvalidOutput([f"{prim} needs {', '.join(missing)}"])
    out: dict[str, Any] = {"action": prim}
    if prim == "wait":
        out["seconds"] = _seconds(values["seconds"], linked)
        return out
    out["target"] = values["target"]
    if prim == "toggle":
        out["value"] = values["value"]
    elif prim == "rotate":
        value, unit = values["value"], values.get("unit")
        num = _NUMBER.match(value)
        if num is not None:
            if num.group(2) and unit and num.group(2) != unit:
                raise InvalidOutput([f"two units for one value: {value!r} and {unit!r}"])
            out["value"] = float(num.group(1))
            unit = unit or num.group(2)
            if unit is not None:
                out["unit"] = _unit(unit)
        else:
            if unit is not None:
                raise InvalidOutput([f"the position {value!r} takes no unit"])
            out["value"] = value
    return out


# Spellings models use for the spec's units; anything else goes to the unit table as written.
_UNIT_WORDS = {"°": "deg", "°C": "degC", "sec": "s", "secs": "s", "second": "s", "seconds": "s",
               "minute": "min", "minutes": "min", "mins": "min", "hz": "Hz", "HZ": "Hz"}


def _unit(u: str) -> str:
    return _UNIT_WORDS.get(u, u)


def _seconds(text: str, linked: Any) -> float:
    m = _NUMBER.match(text.strip())
    if m is None:
        raise InvalidOutput([f"wait needs a number of seconds, not {_clip(text, 40)!r}"])
    value, unit = float(m.group(1)), _unit(m.group(2)) if m.group(2) else "s"
    try:
        seconds = linked.cd.units.convert(value, unit, "s")
    except ValueError as e:
        raise InvalidOutput([f"wait: {e}"]) from None
    if seconds < 0:
        raise InvalidOutput(["wait needs a non-negative number of seconds"])
    return seconds


def _ranges(linked: Any, actions: list[Any]) -> list[str]:
    """Numeric settings outside the control's own range (the dial's end stops)."""
    sym = linked.cd.symbols
    out = []
    for i, a in enumerate(actions, 1):
        if a.primitive != "rotate" or not isinstance(a.value, float):
            continue
        c = sym.controls.get(a.target)
        if c is None or c.range is None:
            continue
        unit = c.value_unit(sym.slots)
        try:
            v = linked.cd.units.convert(a.value, unit, c.unit or unit)
        except ValueError:
            continue
        lo, hi = c.range
        if not lo <= v <= hi:
            from macoplanner.compiler.semantics.values import value_text

            out.append(f"Step{i}: {a.target} is set to {value_text(v, c.unit)}, outside its "
                       f"range [{value_text(lo)}, {value_text(hi)}]{' ' + c.unit if c.unit else ''}")
    return out
