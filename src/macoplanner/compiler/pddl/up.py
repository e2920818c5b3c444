"""The same planning task in unified-planning, and the written files read back.

`to_problem` builds the `unified_planning.model.Problem` of a `model.PTask` directly with
unified-planning's API (boolean fluents, instantaneous actions, conditional effects), so any
engine unified-planning drives can solve it. `read` parses written PDDL with unified-planning's
reader and `read_pddl_lib` with the `pddl` library; `compare` says where two problems differ —
the round-trip check that the text we write is the task we built. Importing this module loads
unified-planning (seconds): only tests, benchmarks and explicit callers do.
"""

from __future__ import annotations

from typing import Any

from macoplanner.compiler.pddl.formulas import Formula
from macoplanner.compiler.pddl.model import PTask


def to_problem(task: PTask) -> Any:
    from unified_planning.model import Fluent, InstantaneousAction, Problem
    from unified_planning.shortcuts import FALSE, TRUE, And, BoolType, Not, Or

    env_fluents = {name: Fluent(name, BoolType()) for name, _ in task.predicates}
    problem = Problem(task.problem)
    for name, _ in task.predicates:
        problem.add_fluent(env_fluents[name], default_initial_value=False)

    def fnode(f: Formula) -> Any:
        tag = f[0]
        if tag == "atom":
            return env_fluents[f[1]]()
        if tag == "true":
            return TRUE()
        if tag == "false":
            return FALSE()
        if tag == "not":
            return Not(fnode(f[1]))
        parts = [fnode(x) for x in f[1]]
        return And(*parts) if tag == "and" else Or(*parts)

    for a in task.actions:
        act = InstantaneousAction(a.name)
        for c in a.preconditions:
            act.add_precondition(fnode(c.formula))
        for e in a.effects:
            cond = fnode(e.condition)
            for p in e.dels:
                act.add_effect(env_fluents[p](), FALSE(), cond)
            for p in e.adds:
                act.add_effect(env_fluents[p](), TRUE(), cond)
        problem.add_action(act)
    for p in task.init:
        problem.set_initial_value(env_fluents[p](), True)
    problem.add_goal(fnode(task.goal))
    from unified_planning.model.metrics import MinimizeActionCosts

    costs = {problem.action(a.name): a.cost for a in task.actions}
    problem.add_quality_metric(MinimizeActionCosts(costs))
    return problem


def read(domain_file: str, problem_file: str) -> Any:
    from unified_planning.io import PDDLReader

    return PDDLReader().parse_problem(domain_file, problem_file)


def read_pddl_lib(domain_file: str, problem_file: str) -> tuple[Any, Any]:
    from pddl import parse_domain, parse_problem

    return parse_domain(domain_file), parse_problem(problem_file)


def compare(built: Any, parsed: Any) -> list[str]:
    """Differences between two unified-planning problems (names, initial state, goals, each
    action's preconditions and effects), as readable lines; empty when they are the same."""
    out: list[str] = []
    fa = sorted(f.name for f in built.fluents)
    fb = sorted(f.name for f in parsed.fluents)
    if fa != fb:
        out.append(f"fluents differ: {sorted(set(fa) ^ set(fb))}")
    ia = sorted(str(k) for k, v in built.explicit_initial_values.items() if v.is_true())
    ib = sorted(str(k) for k, v in parsed.initial_values.items() if v.is_true())
    if ia != ib:
        out.append(f"initial states differ: {sorted(set(ia) ^ set(ib))}")
    if _goal_text(built) != _goal_text(parsed):
        out.append("goals differ")
    if _costs(built) != _costs(parsed):
        out.append("action costs differ")
    acts_b = {a.name: a for a in parsed.actions}
    for a in built.actions:
        b = acts_b.get(a.name)
        if b is None:
            out.append(f"action {a.name} is missing")
            continue
        if _pre_text(a) != _pre_text(b):
            out.append(f"action {a.name}: preconditions differ")
        if _eff_text(a) != _eff_text(b):
            out.append(f"action {a.name}: effects differ")
    extra = set(acts_b) - {a.name for a in built.actions}
    if extra:
        out.append(f"extra actions: {sorted(extra)}")
    return out


def _norm(node: Any) -> str:
    """An expression as text with its operands sorted (And/Or are unordered)."""
    if node.is_and() or node.is_or():
        parts = []
        for x in node.args:
            # (and (and a b) c) reads back flattened
            if (x.is_and() and node.is_and()) or (x.is_or() and node.is_or()):
                parts.extend(_norm(y) for y in x.args)
            else:
                parts.append(_norm(x))
        op = "and" if node.is_and() else "or"
        return f"({op} " + " ".join(sorted(parts)) + ")"
    if node.is_not():
        return f"(not {_norm(node.arg(0))})"
    return str(node)


def _costs(p: Any) -> dict[str, str]:
    out: dict[str, str] = {}
    for m in p.quality_metrics:
        costs = getattr(m, "costs", None)
        if costs:
            out.update({a.name: str(c) for a, c in costs.items()})
    return out


def _goal_text(p: Any) -> list[str]:
    return sorted(_norm(g) for g in p.goals)


def _pre_text(a: Any) -> list[str]:
    out: list[str] = []
    stack = list(a.preconditions)
    while stack:
        c = stack.pop()
        if c.is_and():
            stack.extend(c.args)
        else:
            out.append(_norm(c))
    return sorted(out)


def _eff_text(a: Any) -> list[str]:
    return sorted(f"{_norm(e.condition)} -> {e.fluent} := {e.value}" for e in a.effects)


def solve(problem: Any, *, engine: str = "fast-downward") -> list[str] | None:
    """Solve a problem with a unified-planning engine (default: Fast Downward's satisficing
    configuration, lama-first); the plan as action names, None when it finds none."""
    import unified_planning.shortcuts as up_shortcuts
    from unified_planning.engines import PlanGenerationResultStatus as Status

    up_shortcuts.get_environment().credits_stream = None
    with up_shortcuts.OneshotPlanner(name=engine) as planner:
        result = planner.solve(problem)
    if result.status not in (Status.SOLVED_SATISFICING, Status.SOLVED_OPTIMALLY):
        return None
    return [a.action.name for a in result.plan.actions]
