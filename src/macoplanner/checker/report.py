"""Check reports as people, scripts and code-scanning tools read them.

* human: the plan, one line per step, the violating steps marked `>>` with each violation, the
  rule's text and the manual's quote; `--trace` adds the rollout (state per step, the labels
  of each trace position, automatic transitions).
* json: exactly the check report (`ir_schema.plan.CheckReport`).
* sarif: SARIF 2.1.0, one result per violation, located at the step in the plan file, with
  the manual passage as a related location.
"""

from __future__ import annotations

from typing import Any

from macoplanner.checker.verify import CheckResult, to_report
from macoplanner.compiler.semantics.conditions import NO_ACTION
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.compiler.semantics.values import value_text


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def source_text(src: Any) -> str:
    file, (a, b), quote = src
    where = f"{file}:{a}" if a == b else f"{file}:{a}-{b}"
    return f'{where}: "{quote}"' if quote else where


def render_human(result: CheckResult, actions: list[Action], plan_file: str, *,
                 trace: bool = False) -> str:
    sym = result.linked.cd.symbols
    n = len(actions)
    head = (f"{plan_file}: {result.verdict} (device {result.device}, {_plural(n, 'step')}"
            + (f", {_plural(len(result.findings), 'violation')})" if result.findings else ")"))
    out = [head, ""]
    by_step: dict[int, list[Any]] = {}
    for f in result.findings:
        by_step.setdefault(f.step, []).append(f)
    if 0 in by_step:
        out.append(">>  0  (initial state)")
        out.extend(_finding_lines(by_step[0]))
    stopped = result.rollout.stopped
    for i, a in enumerate(actions, 1):
        mark = ">>" if i in by_step else "  "
        note = ""
        if stopped is not None and i > stopped:
            note = f"   (not rolled out: the rollout stopped at step {stopped})"
        out.append(f"{mark} {i:>2}  {a.text(sym)}{note}")
        if i in by_step:
            out.extend(_finding_lines(by_step[i]))
    if trace:
        out.append("")
        out.extend(trace_lines(result))
    return "\n".join(out).rstrip() + "\n"


def _finding_lines(findings: list[Any]) -> list[str]:
    out = []
    for f in findings:
        out.append(f"       {f.kind} {f.rule}: {f.message}")
        if f.formula:
            out.append(f"         rule: {f.formula}")
        if f.source is not None:
            out.append(f"         manual: {source_text(f.source)}")
    return out


# ------------------------------------------------------------------ --trace


def _state_line(sym: Any, s: list[Any]) -> str:
    return " ".join(f"{info.name}={value_text(v, info.unit)}"
                    for info, v in zip(sym.slots, s, strict=True))


def _diff(sym: Any, a: list[Any], b: list[Any]) -> str:
    parts = []
    for info, x, y in zip(sym.slots, a, b, strict=True):
        if x is not y and x != y:
            parts.append(f"{info.name}: {value_text(x, info.unit)} → {value_text(y, info.unit)}")
    return ", ".join(parts) or "no change"


def _labels(result: CheckResult, letter: Any) -> str:
    atoms = result.linked.cd.atoms
    bits, unknown = letter if isinstance(letter, tuple) else (letter, 0)
    shown = [a.text for k, a in enumerate(atoms) if (bits >> k) & 1]
    shown += [f"{a.text}?" for k, a in enumerate(atoms) if (unknown >> k) & 1]
    return "{" + ", ".join(shown) + "}"


def trace_lines(result: CheckResult) -> list[str]:
    """The rollout ξ = ⟨x0, u1, x1, …⟩ with the label of every trace position."""
    r = result.rollout
    cd = result.linked.cd
    sym = cd.symbols
    view = result.linked.view(r.three_valued)
    out = ["rollout:", f"  x0  {_state_line(sym, r.x0)}"]
    for i, st in enumerate(r.steps, 1):
        out.append(f"  u{i}  {st.plan.text}")
        out.append(f"      L(x{i - 1}, u{i}) = {_labels(result, r.labels[i - 1])}")
        out.append(f"      effects: {_diff(sym, st.before, st.after_action)}")
        prev = st.after_action
        for ai, state, _written in st.autos:
            out.append(f"      auto {cd.autos[ai].name}: {_diff(sym, prev, state)}")
            prev = state
        out.append(f"  x{i}  {_state_line(sym, st.after)}")
    if r.stopped is not None:
        k = r.stopped
        out.append(f"  u{k}  {r.stopped_plan.text if r.stopped_plan else ''}")
        out.append(f"      L(x{k - 1}, u{k}) = {_labels(result, r.labels[k - 1])}")
        why = ("its angle is at no position" if r.stopped_plan and r.stopped_plan.fault
               else "a precondition of it fails")
        out.append(f"      stopped: step {k} cannot be carried out ({why}), so its effects "
                   "are not modelled")
    else:
        n = len(r.steps)
        out.append(f"      L_T(x{n}) = {_labels(result, view.label(r.final, NO_ACTION))}")
    return out


# ------------------------------------------------------------------ json and sarif


def render_json(result: CheckResult) -> str:
    from macoplanner.grammar.diagnostics import json_text

    return json_text(to_report(result).model_dump(mode="json"))


def render_sarif(result: CheckResult, plan_file: str, plan_text: str | None) -> str:
    """The findings as diagnostics at their steps in the plan file, through the one SARIF
    writer; each rule is described by its formula, each result links the manual passage."""
    from macoplanner.compiler.semantics.jsonpos import positions
    from macoplanner.grammar.diagnostics import (
        Diagnostic,
        SarifRule,
        sarif_location,
    )
    from macoplanner.grammar.diagnostics import render_sarif as sarif

    pos = positions(plan_text) if plan_text else {}
    rules: dict[str, SarifRule] = {}
    diags, extras = [], []
    for f in result.findings:
        rules.setdefault(f.rule, SarifRule(f.rule, f.rule, f"{f.kind} check {f.rule}",
                                           f.formula or f.rule))
        line, col = pos.get(("steps", f.step - 1), pos.get(("steps",), (1, 1)))
        diags.append(Diagnostic(plan_file, line, col, line, col + 1, "error", f.rule,
                                f"step {f.step}: {f.message}"))
        extra: dict[str, Any] = {"properties": {"kind": f.kind, "step": f.step}}
        if f.source is not None:
            file, (a, b), quote = f.source
            extra["relatedLocations"] = [{
                "id": 0, **sarif_location(file, {"startLine": a, "endLine": b}),
                "message": {"text": quote or "manual source"},
            }]
        extras.append(extra)
    return sarif(diags, rules=list(rules.values()), extras=extras,
                 properties={"verdict": result.verdict, "device": result.device})
