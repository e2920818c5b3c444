"""Violation-guided repair prompts (paper, appendix A, "Violation-guided plan repair").

`repair_prompt(report, plan, device)` turns a rejected plan's report into the prompt a
proposer gets for its next attempt: the instructions of the paper's repair prompt, the goal
and evidence (when known), the device state, the previous candidate plan, and for each
violation its rule id, the offending step, the pre-action state, what the manual says, and the
kind of fix that removes it (insert a prerequisite, reorder, remove, change a value, append).
The text depends only on its inputs (no clocks, no dict-order surprises): the same rejection
always yields the same prompt, so repairs are reproducible and the text can be golden-tested.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from macoplanner.ir_schema import model as M
    from macoplanner.ir_schema.ltlf import Formula

INSTRUCTIONS = (
    "You are a violation-guided plan-repair module for industrial panel operation. Given the "
    "user goal, the current device state, the retrieved evidence, the previous candidate plan, "
    "the localized LTL/FSM violation report and the allowed primitive library below, revise "
    "only the steps needed to remove the reported violations. Preserve every valid prefix, "
    "insert missing prerequisites or verification actions when required, and do not introduce "
    "actions outside the primitive library. If the constraints cannot be satisfied, return "
    "INFEASIBLE. Otherwise, output only the revised sequence in the format: "
    "StepX: {Action primitive}, {Parameters}."
)


def _scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "unknown"
    if isinstance(v, float) and v == int(v):
        return str(int(v))
    return str(v)


def _state_text(state: dict[str, Any], units: dict[str, str | None]) -> str:
    parts = []
    for k, v in state.items():
        unit = units.get(k)
        shown = _scalar(v)
        if unit and isinstance(v, int | float) and not isinstance(v, bool):
            shown += f" {unit}"
        parts.append(f"{k}={shown}")
    return ", ".join(parts) or "(no state variables)"


def _units(device: M.Device) -> dict[str, str | None]:
    from macoplanner.compiler.symbols import implicit_states

    return {s.name: s.unit for s in (*device.states, *implicit_states(device))}


def step_line(i: int, step: Any) -> str:
    """`Step2: toggle, LOAD_SWITCH, OFF` — the paper's output format."""
    d = step if isinstance(step, dict) else step.model_dump(exclude_none=True)
    params = [str(d[k]) if k != "value" else _scalar(d[k])
              for k in ("target", "value", "unit", "condition", "seconds") if d.get(k) is not None]
    return f"Step{i}: {', '.join([d['action'], *params])}"


def _initial_state(plan: Any, device: M.Device) -> dict[str, Any]:
    """Spec defaults (implicit control states included) overridden by the plan's state."""
    from macoplanner.compiler.symbols import implicit_states
    from macoplanner.ir_schema import expr as X

    out: dict[str, Any] = {}
    for s in (*device.states, *implicit_states(device)):
        d = s.default
        if isinstance(d, X.Ref):
            out[s.name] = d.name
        elif isinstance(d, X.BoolLit):
            out[s.name] = d.value
        elif isinstance(d, X.Quantity):
            from macoplanner.ir_schema.units import convert

            out[s.name] = convert(d.value, d.unit or s.unit, s.unit)
        elif s.type == "enum" and s.values:
            out[s.name] = s.values[0]
        elif s.type == "bool":
            out[s.name] = False
        else:
            out[s.name] = float(s.range[0]) if s.range else 0.0
    for k, v in dict(plan.initial_state).items():
        out[k] = v
    return out


def library(device: M.Device) -> list[str]:
    from macoplanner.compiler.semantics.compiled import control_actions
    from macoplanner.ir_schema import expr as X

    def fits(c: Any, prim: str) -> bool:
        return prim in control_actions(c)

    states = {s.name: s for s in device.states}
    press = [c.name for c in device.controls if fits(c, "press")]
    toggle = []
    rotate = []
    for c in device.controls:
        positions = c.positions or (states[c.bind].values if c.bind in states else ())
        if fits(c, "toggle") and positions:
            toggle.append(f"{c.name} {{{', '.join(positions)}}}")
        if fits(c, "rotate"):
            if positions:
                rotate.append(f"{c.name} {{{', '.join(positions)}}}")
            elif c.range is not None:
                unit = f" {c.unit}" if c.unit else ""
                rotate.append(f"{c.name} [{X.fmt_number(c.range[0])}, "
                              f"{X.fmt_number(c.range[1])}]{unit}")
            elif c.geometry.rotation is not None:
                lo, hi = c.geometry.rotation
                unit = f" {c.geometry.rotation_unit}" if c.geometry.rotation_unit else ""
                rotate.append(f"{c.name} {X.fmt_number(lo)} .. {X.fmt_number(hi)}{unit}")
    lines = [f"- move_to(target): {', '.join(c.name for c in device.controls)}"]
    if press:
        lines.append(f"- press(target): {', '.join(press)}")
    if toggle:
        lines.append(f"- toggle(target, value): {'; '.join(toggle)}")
    if rotate:
        lines.append(f"- rotate(target, value[, unit]): {'; '.join(rotate)}")
    lines.append("- verify(condition): a condition over the state variables, controls and "
                 "LEDs, e.g. LED_NAME == ON")
    lines.append("- wait(seconds)")
    return lines


def fix_hint(v: Any, device: M.Device, n_steps: int) -> str:
    """What kind of change removes violation `v` (deterministic, from its kind and rule)."""
    k = v.step
    if v.kind == "precondition":
        cond = (v.formula or "").removeprefix("requires ")
        return (f"insert a prerequisite step before step {k} that makes {cond} true, or remove "
                f"step {k} if it is not needed")
    if v.kind == "safety":
        clause = next((s for s in device.safety if s.name == v.rule), None)
        from macoplanner.ir_schema import expr as X

        trig = X.to_text(clause.trigger) if clause is not None else "its trigger"
        return (f"step {k} is forbidden while {trig}: insert a step before it that ends that "
                f"condition, move it to where the condition no longer holds, or remove it")
    if v.kind == "fsm":
        legal = (v.formula or "").split(": ", 1)[-1]
        return (f"the mode change at step {k} is not allowed; legal changes: {legal}. Insert "
                f"the intermediate step(s) before step {k}, or reorder the steps")
    if v.kind == "parameter":
        return f"change the value given at step {k} so that it lies within {v.formula}"
    if v.kind == "verify":
        return (f"the check at step {k} fails in the predicted state: insert the missing "
                "action(s) before it, or correct the expected condition")
    rule = next((r for r in device.rules if r.name == v.rule), None)
    if v.message.startswith("the plan ends before"):
        return "append the missing steps at the end of the plan so that the rule is satisfied"
    if rule is None:
        return _generic(k)
    from macoplanner.ir_schema import expr as X

    a = [X.to_text(x) for x in rule.args]
    if rule.template == "forbid":
        return f"remove step {k}, or insert a step before it that makes {a[1]} false"
    if rule.template in ("precedence", "precedence_first"):
        return f"insert a prerequisite step before step {k} that makes {a[0]} true"
    if rule.template == "invariant":
        return (f"the state before step {k} breaks the invariant {a[0]}: reorder or insert "
                "steps so that it holds at every step")
    if rule.template == "absence":
        return f"remove step {k}: once {a[0]} has held, {a[1]} must never happen"
    if rule.template == "response":
        return f"add steps after step {k} that make {a[1]} true"
    if rule.template == "response_within":
        return (f"make {a[1]} true sooner: shorten or split the waits up to step {k}, or "
                "insert the steps that make it true before them")
    if rule.template == "next":
        return f"make the step right after the one where {a[0]} holds one that makes {a[1]} true"
    need = _required_condition(rule.formula)
    if need is not None:
        return (f"insert a prerequisite step before step {k} that makes {need} true, or remove "
                f"step {k}")
    return _generic(k)


def _generic(k: int) -> str:
    return (f"insert a prerequisite step before step {k}, reorder the steps, or remove step "
            f"{k}, so that the rule holds when step {k} happens")


def _required_condition(f: Formula) -> str | None:
    """q of a rule `G(p -> q)` whose q is a plain state condition, else None."""
    from macoplanner.ir_schema import ltlf

    if not (isinstance(f, ltlf.Always) and isinstance(f.a, ltlf.Implies)):
        return None
    q = f.a.b
    if any(isinstance(g, ltlf.PAST_TYPES + ltlf.FUTURE_TYPES) for g in ltlf.subformulas(q)):
        return None
    return ltlf.to_text(q)


def repair_prompt(report: Any, plan: Any, device: M.Device, *, goal: str | None = None,
                  evidence: Sequence[str] = ()) -> str:
    """The repair prompt for a rejected plan (`CheckReport`, `Plan`, IR `Device`)."""
    lines = [INSTRUCTIONS, ""]
    lines.append(f"User goal: {goal if goal else '(not given)'}")
    title = f" ({device.title})" if device.title else ""
    lines.append(f"Device: {device.name}{title}")
    units = _units(device)
    lines.append(f"Current device state: {_state_text(_initial_state(plan, device), units)}")
    lines.append("")
    lines.append("Retrieved evidence:")
    if evidence:
        lines.extend(f"- {e}" for e in evidence)
    else:
        lines.append("- (none)")
    lines.append("")
    lines.append("Previous candidate plan:")
    steps = list(plan.steps)
    lines.extend(step_line(i, s) for i, s in enumerate(steps, 1))
    if not steps:
        lines.append("(empty)")
    lines.append("")
    vs = list(report.violations)
    lines.append(f"Violation report ({len(vs)} violation{'s' if len(vs) != 1 else ''}):")
    for n, v in enumerate(vs, 1):
        at = ""
        if 1 <= v.step <= len(steps):
            at = f" ({step_line(v.step, steps[v.step - 1]).split(': ', 1)[1]})"
        lines.append(f"{n}. [{v.kind}] {v.rule} at step {v.step}{at}")
        lines.append(f"   problem: {v.message}")
        lines.append(f"   pre-action state: {_state_text(dict(v.state_before), units)}")
        if v.formula:
            lines.append(f"   rule: {v.formula}")
        if v.source is not None:
            a, b = v.source.lines
            where = f"{v.source.file}:{a}" if a == b else f"{v.source.file}:{a}-{b}"
            if v.source.quote:
                lines.append(f'   the manual says ({where}): "{v.source.quote}"')
            else:
                lines.append(f"   the manual: {where}")
        lines.append(f"   fix: {fix_hint(v, device, len(steps))}")
    lines.append("")
    lines.append("Allowed primitive library:")
    lines.extend(library(device))
    return "\n".join(lines) + "\n"
