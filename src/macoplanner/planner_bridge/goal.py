"""The goal of a task: an explicit `--goal` (task.json or a condition), or the postcondition
of the manual procedure that best matches the instruction.

The matching procedure is chosen from the instruction alone — never from the state — so an
instruction whose procedure cannot run in the current state keeps that procedure's goal and
ends in a rejection, instead of silently turning into some other procedure that happens to
be runnable. Matching = word overlap with the title (Jaccard, the deterministic decomposer's
measure) plus the dense similarity of the instruction to the procedure's evidence item.

A candidate plan reaches the goal when the goal holds, by the checker's three-valued
evaluation, in the final state of the verifier's own rollout; unknown counts as not reached.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from macoplanner.grammar.diagnostics import UnusableInput
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import model as M


@dataclass(frozen=True)
class Goal:
    condition: X.Expr
    source: str  # where it came from, for the report
    procedure: str | None = None

    @property
    def text(self) -> str:
        return X.to_text(self.condition)


class GoalError(UnusableInput, ValueError):
    """An explicit goal that names unknown things or does not parse (exit 2)."""


def _value_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float | int):
        return X.fmt_number(float(v))
    return str(v)


def condition_of(goal: Any) -> X.Expr:
    """task.json's `goal`: a map variable → value (a conjunction), or a condition string."""
    from macoplanner.grammar.diagnostics import SpecError
    from macoplanner.grammar.parser import parse_condition

    if isinstance(goal, dict):
        if not goal:
            raise GoalError("the goal is empty")
        parts = []
        for k, v in goal.items():
            if isinstance(v, bool):
                parts.append(k if v else f"!{k}")
            else:
                parts.append(f"{k} == {_value_text(v)}")
        text = " & ".join(parts)
    elif isinstance(goal, str) and goal.strip():
        text = goal
    else:
        raise GoalError("a goal is a map of variable: value or a condition")
    try:
        return parse_condition(text)
    except SpecError as e:
        d = e.diagnostics[0]
        raise GoalError(f"the goal does not parse: {d.message} (at column {d.column} of "
                        f"{text!r})") from None


def check_goal(goal: Goal, linked: Any) -> None:
    """Lower the goal once against the device: unknown names are a usage error."""
    from macoplanner.compiler.semantics import conditions as C

    cd = linked.cd
    try:
        C.Lowerer(cd.symbols, cd.units).lower(goal.condition)
    except C.LowerError as e:
        hint = f" ({e.help})" if e.help else ""
        raise GoalError(f"goal {goal.text}: {e.message}{hint}") from None


def goal_holds(goal: Goal, linked: Any, final: list[Any]) -> bool | None:
    from macoplanner.compiler.semantics import conditions as C

    cd = linked.cd
    return C.eval3(C.Lowerer(cd.symbols, cd.units).lower(goal.condition), final)


def rank_procedures(q: str, device: M.Device, similarity: dict[str, float] | None = None
                    ) -> list[tuple[str, float]]:
    """Procedures by how well their title (and evidence item) match the instruction."""
    from macoplanner.planner_bridge.retrieval.decompose import words

    qw = words(q)
    out = []
    for p in device.procedures:
        tw = words(p.title) | words(p.name.replace("_", " "))
        jac = len(qw & tw) / len(qw | tw) if qw and tw else 0.0
        out.append((p.name, jac + (similarity or {}).get(p.name, 0.0)))
    out.sort(key=lambda t: (-t[1], t[0]))
    return out


def procedure_goal(device: M.Device, name: str) -> Goal | None:
    proc = next((p for p in device.procedures if p.name == name), None)
    if proc is None or proc.post is None:
        return None
    return Goal(proc.post, f"postcondition of {proc.name} \"{proc.title}\"", proc.name)
