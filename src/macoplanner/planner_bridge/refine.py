"""Counterexample-guided constraint refinement: encode only the constraints that matter.

Exploring a device with every rule enforced at once multiplies the state by every timer and
setpoint any rule reads (motor_drive, engine: millions of abstract states). Most of them are
irrelevant to a given goal. So a task is solved under a growing set S of enforced constraints:

1. explore with S enforced (only the slots S and the goal depend on are kept), take a
   shortest plan;
2. verify it with the checker against *every* constraint of the universe U;
3. accepted: it is a shortest plan under U too (a shortest plan under S ⊆ U is no longer
   than one under U); rejected: add the violated constraints to S and go to 1;
4. no plan under S: the goal is unreachable under U, and S is the *core* that proves it.

A violation of a constraint already in S would mean the abstraction and the checker disagree:
that is a bug, reported with both views (`Disagreement`), never papered over.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from macoplanner.compiler.pddl.explore import (
    MAX_NODES,
    Exploration,
    constraints_of,
    explore_task,
    shortest_path,
)
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.patterns import Action

MAX_ROUNDS = 64


class Disagreement(Exception):
    """The abstraction says a plan is legal, the checker says it is not (a bug)."""

    def __init__(self, message: str, plan: list[Action], findings: list[Any]) -> None:
        super().__init__(message)
        self.plan = plan
        self.findings = findings


@dataclass
class Outcome:
    reachable: bool
    enforced: frozenset[str]  # the final S: the constraints encoded
    exploration: Exploration
    actions: list[Action] | None = None  # the verified plan (reachable)
    violations: list[Any] = field(default_factory=list)  # of U-outside constraints (relaxed)
    rounds: int = 0
    explored: int = 0  # nodes explored over all rounds


def holds(cond: tuple[Any, ...], state: list[Any]) -> bool:
    from macoplanner.compiler.semantics.conditions import eval3

    return eval3(cond, state) is True


def verify_actions(linked: LinkedDevice, actions: list[Action], x0: list[Any]) -> Any:
    """The checker's verdict on normalized actions from the real initial state."""
    from macoplanner.checker.verify import check

    return check(linked, actions, list(x0))


def solve(linked: LinkedDevice, x0: list[Any], goal: tuple[Any, ...] | None,
          universe: Iterable[str] | None = None, *, start: Iterable[str] = (),
          max_nodes: int = MAX_NODES,
          extra_values: dict[str, list[float]] | None = None) -> Outcome:
    """Reach `goal` from x0 under the constraint ids `universe` (default: all of them)."""
    cd = linked.cd
    every = constraints_of(cd)
    U = frozenset(every if universe is None else universe)
    S = frozenset(start) & U
    explored = 0
    for rounds in range(1, MAX_ROUNDS + 1):
        ex = explore_task(linked, x0, goal, S, stop_at_goal=True, max_nodes=max_nodes,
                          extra_values=extra_values)
        explored += len(ex.nodes)
        found = shortest_path(ex)
        if found is None:
            return Outcome(False, S, ex, rounds=rounds, explored=explored)
        actions = [e.action for e in found[0]]
        result = verify_actions(linked, actions, x0)
        broken = {f.rule for f in result.findings}
        inside = broken & S | {f.rule for f in result.findings if f.kind == "precondition"}
        if inside or result.rollout.stopped is not None:
            raise Disagreement(
                f"{cd.name}: the abstraction found a plan that breaks constraints it enforces "
                f"({', '.join(sorted(inside)) or 'a precondition'})", actions, result.findings)
        if goal is not None and not holds(goal, result.rollout.final):
            raise Disagreement(f"{cd.name}: the abstraction's plan does not reach the goal in "
                               "the checker's rollout", actions, result.findings)
        new = broken & U
        if not new:
            rest = [f for f in result.findings if f.rule not in U]
            return Outcome(True, S, ex, actions, rest, rounds, explored)
        S = S | new
    raise RuntimeError(f"{cd.name}: constraint refinement did not converge")
