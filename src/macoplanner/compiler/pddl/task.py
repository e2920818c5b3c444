"""task.json (docs/formats.md): reading, validation, and resolution against a compiled device.

A task is a device, a partial initial state (the rest takes the spec's defaults, through the
checker's Abs()) and a goal: a map `variable: value` (a conjunction) or a condition in the
spec's expression syntax. Problems are `checker.plans.InputError`s with JSON paths and
did-you-mean hints, rendered as `file:line:col` diagnostics (exit 2).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.plans import InputError, Issue, read_json, schema_issues
from macoplanner.compiler.semantics.values import UNKNOWN, fmt_number


@dataclass(frozen=True)
class ResolvedTask:
    """A task bound to its device: the initial state as a slot list, the goal lowered."""

    device: str
    initial_state: dict[str, Any]
    x0: list[Any]
    goal: tuple[Any, ...] | None  # lowered condition (checker.conditions); None: no goal
    goal_text: str | None
    # facts declared `= unknown` the task did not confirm, at their restrictive value
    assumed: dict[str, bool] = field(default_factory=dict)


def load_task(path: str | Path) -> tuple[Any, str]:
    """Read and validate a task.json; returns the `ir_schema.plan.Task` and the file text."""
    from pydantic import ValidationError

    from macoplanner.ir_schema.plan import Task

    text, obj = read_json(path)
    if not isinstance(obj, dict):
        raise InputError([Issue("E101", "a task is a JSON object with device, initial_state "
                                "and goal")], str(path), text)
    try:
        return Task.model_validate(obj), text
    except ValidationError as e:
        raise InputError(schema_issues(e), str(path), text) from None


def goal_text(goal: dict[str, Any] | str) -> str:
    """A goal map as a condition in the spec's syntax (`engine == STOPPED & load == OFF`)."""
    if isinstance(goal, str):
        return goal
    parts = []
    for k, v in goal.items():
        if isinstance(v, bool):
            parts.append(f"{k} == {'true' if v else 'false'}")
        elif isinstance(v, int | float):
            parts.append(f"{k} == {fmt_number(float(v))}")
        else:
            parts.append(f"{k} == {v}")
    return " & ".join(parts)


def resolve(linked: LinkedDevice, initial_state: dict[str, Any],
            goal: dict[str, Any] | str | None) -> ResolvedTask:
    """x0 = Abs(initial_state) and the goal lowered to the checker's conditions. Every value
    must be known: a plan cannot be searched from an unknown state. A fact declared
    `= unknown` that the task does not confirm is searched at its restrictive value (the one
    no constraint reads as permitting: `semantics/facts.py`), so no step relies on it."""
    from macoplanner.compiler.semantics.abstraction import abstract

    cd = linked.cd
    x = abstract(cd, initial_state)
    assumed: dict[str, bool] = {}
    for i, v in enumerate(x.values):
        name = cd.symbols.slots[i].name
        if v is UNKNOWN and name in cd.restrictive and name not in initial_state:
            x.values[i] = assumed[name] = cd.restrictive[name]
    unknown = [cd.symbols.slots[i].name for i, v in enumerate(x.values) if v is UNKNOWN]
    if unknown:  # fail closed: no plan is searched on a guessed fact
        raise InputError([Issue("E105", f"the initial state leaves {', '.join(unknown)} "
                                "unknown; reachability needs every value",
                                ("initial_state",), "confirm " + ", ".join(unknown)
                                + " in the initial state (facts declared `= unknown` have no "
                                "default)")])
    lowered = None
    text = None
    if goal is not None:
        if isinstance(goal, dict):
            if not goal:
                raise InputError([Issue("E101", "the goal is empty", ("goal",))])
            for k, v in goal.items():  # each entry on its own, for precise paths
                _lower(linked, goal_text({k: v}), ("goal", k))
        text = goal_text(goal)
        lowered = _lower(linked, text, ("goal",))
    return ResolvedTask(cd.name, dict(initial_state), x.values, lowered, text, assumed)


def _lower(linked: LinkedDevice, text: str, path: tuple[str, ...]) -> tuple[Any, ...]:
    from macoplanner.compiler.semantics.conditions import Lowerer, LowerError
    from macoplanner.grammar.diagnostics import SpecError
    from macoplanner.grammar.parser import parse_condition
    from macoplanner.ir_schema import expr as X

    try:
        expr = parse_condition(text)
    except SpecError as e:
        d = e.diagnostics[0]
        raise InputError([Issue("E101", f"the goal does not parse: {d.message} (at column "
                                f"{d.column} of {json.dumps(text)})", path, d.help)]) from None
    for atom in X.atoms_of(expr):
        if isinstance(atom, X.Pattern):
            raise InputError([Issue("E101", f"the goal is a condition on the state; "
                                    f"'{X.pattern_text(atom)}' is an action", path)])
    cd = linked.cd
    try:
        return Lowerer(cd.symbols, cd.units).lower(expr)
    except LowerError as e:
        code = "E104" if e.code == "E010" else "E105"
        raise InputError([Issue(code, f"goal: {e.message}", path, e.help)]) from None
