"""The `plan` verb's report: JSON for scripts, text for people.

JSON: `{"verdict", "plan", "candidates", "evidence", ...}` — `plan` is the plan.json object
of the verified candidate or null; every candidate carries its plan, the verifier's
violations and why it was rejected. Human: the evidence used, each candidate with the
verifier's findings at the steps they concern, then the final plan or the rejection.
"""

from __future__ import annotations

from typing import Any

from macoplanner.grammar.diagnostics import json_text
from macoplanner.planner_bridge.loop import Candidate, Outcome


def _plan_json(plan: Any) -> Any:
    return plan.model_dump(mode="json", exclude_none=True) if plan is not None else None


def candidate_json(c: Candidate) -> dict[str, Any]:
    out: dict[str, Any] = {
        "attempt": c.attempt, "proposer": c.proposer, "source": c.source, "status": c.status,
        "feedback": c.feedback, "reason": c.reason, "plan": _plan_json(c.plan),
        "violations": ([v.model_dump(mode="json", exclude_none=True) for v in c.report.violations]
                       if c.report is not None else []),
        "goal_reached": c.goal_reached,
    }
    if c.problems:
        out["problems"] = c.problems
    if c.answer is not None:
        out["answer"] = c.answer
    if c.prompt is not None:
        out["prompt"] = c.prompt
    return out


def report_json(outcome: Outcome, info: dict[str, Any], evidence: Any) -> str:
    doc = {
        "verdict": outcome.verdict,
        "plan": _plan_json(outcome.plan),
        "candidates": [candidate_json(c) for c in outcome.candidates],
        "evidence": evidence.to_json(),
        **info,
        "reason": outcome.reason,
        "decision": {
            "config": outcome.config.name,
            "uses_verifier": outcome.config.verifier_decides,
            "action": outcome.decision,
            "candidate": outcome.decided.attempt if outcome.decided is not None else None,
        },
    }
    return json_text(doc)


def _step_text(step: Any) -> str:
    from macoplanner.checker.feedback import step_line

    return step_line(0, step).split(": ", 1)[1]


def _candidate_lines(c: Candidate) -> list[str]:
    src = f" {c.source}" if c.source else ""
    fb = f", answering {c.feedback} feedback" if c.feedback else ""
    head = f"candidate {c.attempt} ({c.proposer}{src}{fb}): {c.status.upper()}"
    if c.reason:
        head += f" — {c.reason}"
    out = [head]
    by_step: dict[int, list[Any]] = {}
    if c.report is not None:
        for v in c.report.violations:
            by_step.setdefault(v.step, []).append(v)
    steps = list(c.plan.steps) if c.plan is not None else []
    for v in by_step.get(0, []):
        out.extend(_violation_lines(v, "   0  (initial state)"))
    for i, s in enumerate(steps, 1):
        if i in by_step:
            out.append(f"  >> {i:>2}  {_step_text(s)}")
            for v in by_step[i]:
                out.extend(_violation_lines(v))
        else:
            out.append(f"     {i:>2}  {_step_text(s)}")
    for k in sorted(k for k in by_step if k > len(steps) or (k == len(steps) == 0)):
        for v in by_step[k]:
            out.extend(_violation_lines(v, "  >> end"))
    for p in c.problems:
        out.append(f"        invalid: {p}")
    if c.answer is not None and c.status == "invalid":
        shown = c.answer.strip().splitlines()[:12]
        out.append("        answer was:")
        out.extend(f"        | {ln}" for ln in shown)
    return out


def _violation_lines(v: Any, head: str | None = None) -> list[str]:
    out = [head] if head else []
    out.append(f"          {v.kind} {v.rule}: {v.message}")
    if v.source is not None:
        a, b = v.source.lines
        where = f"{v.source.file}:{a}" if a == b else f"{v.source.file}:{a}-{b}"
        quote = f' "{v.source.quote}"' if v.source.quote else ""
        out.append(f"            manual {where}{quote}")
    return out


def report_human(outcome: Outcome, info: dict[str, Any], evidence: Any) -> str:
    out = [f"plan \"{info['instruction']}\" for {info['device']}",
           f"config: {outcome.config.name} — {outcome.config.summary}",
           f"proposer: {info['proposer']}; repairs allowed: {info['max_repairs']}"]
    goal = info.get("goal")
    out.append(f"goal: {goal['condition']} ({goal['source']})" if goal else
               "goal: none (the plan only has to be legal)")
    out.append(f"state: {info['state'] or '(spec defaults)'}")
    out.append("")
    out.append(f"evidence ({len(evidence.items)} item{'s' if len(evidence.items) != 1 else ''}, "
               f"retrieval {evidence.config}, decomposer {evidence.decomposer}):")
    for n, r in enumerate(evidence.items, 1):
        e = r.evidence
        a, b = e.lines
        where = (f"{e.file}:{a}" if a == b else f"{e.file}:{a}-{b}") if e.file else "(no source)"
        out.append(f"  {n:>2}. [{e.type} {r.score:.2f}] {e.id} — {where}")
    if not evidence.items:
        out.append("  (none)")
    out.append("")
    for c in outcome.candidates:
        out.extend(_candidate_lines(c))
        out.append("")
    if outcome.verdict == "verified":
        n = len(outcome.plan.steps)
        out.append(f"VERIFIED: {outcome.reason}. The plan ({n} step{'s' if n != 1 else ''}):")
        out.extend(f"  Step{i}: {_step_text(s)}" for i, s in enumerate(outcome.plan.steps, 1))
    else:
        out.append(f"REJECTED: {outcome.reason}.")
        if outcome.decided is not None and outcome.decision == "execute":
            out.append(f"  ({outcome.config.name} has no verifier in its decision and would run "
                       f"candidate {outcome.decided.attempt} as is.)")
        out.append("  No plan is issued; nothing may be executed.")
    return "\n".join(out) + "\n"
