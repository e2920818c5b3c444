"""`macoplanner reach TASK.json --specs DIR [--format human|json] [--pddl-out DIR]`.

Reachable: the shortest plan Fast Downward finds (optimal `astar(blind())` on the task's
PDDL), mapped back to plan.json and verified by the checker. Unreachable: why — whether the
goal is unreachable even in the bare action model (the device's own `requires` only), else the
minimal sets of rules / safety clauses / parameter limits / Safety FSMs whose relaxation makes
it reachable, each found by re-solving with the set relaxed and shown with the plan that then
works and what it violates.

JSON: {"reachable": bool, "plan": plan.json or null, "blocking": [[ids...], ...],
"bare_model_reachable": bool}. Exit 0 reachable, 1 unreachable, 2 unusable input (or a task
too large to decide within --max-states), 3 internal error — including a disagreement between
the planner and the verifier, which is a bug and is printed with both views.
Only argparse and the shared verb layer are imported here.
"""

from __future__ import annotations

import argparse
from typing import Any

from macoplanner.cli.common import ExitCode, add_format


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("task", metavar="TASK.json", help="device, initial_state and goal")
    p.add_argument("--specs", required=True, metavar="DIR", action="append",
                   help="spec folder or file (repeatable)")
    add_format(p)
    p.add_argument("--pddl-out", metavar="DIR",
                   help="also write the PDDL Fast Downward solved (domain.pddl, problem.pddl)")
    p.add_argument("--max-states", type=int, default=None, metavar="N",
                   help="explore at most N abstract states per search")
    p.add_argument("--no-cache", action="store_true",
                   help="compile the specs afresh, without the on-disk cache")


def run(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from macoplanner.compiler.pddl import inputs
    from macoplanner.compiler.pddl.explore import MAX_NODES, AbstractionTooLarge
    from macoplanner.grammar.diagnostics import json_text
    from macoplanner.planner_bridge import diagnose
    from macoplanner.planner_bridge import fast_downward as fdp
    from macoplanner.planner_bridge.refine import Disagreement

    handle, resolved = inputs.load(args.specs, args.task, use_cache=not args.no_cache)
    cap = args.max_states or MAX_NODES
    if cap < 1:
        raise inputs.usage("--max-states must be at least 1")
    try:
        sol = fdp.solve_task(handle, resolved, max_nodes=cap)
        diag = None
        if not sol.reachable:
            diag = diagnose.diagnose(handle.linked, resolved.x0, resolved.goal, core=sol.core,
                                     extra_values=handle.extra_values, max_nodes=cap)
    except AbstractionTooLarge as e:
        raise inputs.usage(f"{e}: cannot decide this task within {cap} abstract states "
                           "(raise --max-states, or narrow the initial state)", "E105",
                           args.task) from None
    except Disagreement as e:  # a bug: both views first, then the internal error
        _print_disagreement(e)
        raise
    if args.pddl_out:
        out = Path(args.pddl_out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "domain.pddl").write_text(sol.domain, encoding="utf-8")
        (out / "problem.pddl").write_text(sol.problem, encoding="utf-8")
    doc = {
        "reachable": sol.reachable,
        "plan": sol.plan,
        "blocking": diag.blocking if diag else [],
        "bare_model_reachable": True if sol.reachable else bool(diag and diag.bare_reachable),
    }
    if args.format == "json":
        sys.stdout.write(json_text(doc))
    else:
        sys.stdout.write(human(handle, resolved, sol, diag))
    return ExitCode.OK if sol.reachable else ExitCode.NO


def _step_text(handle: Any, a: Any) -> str:
    return a.text(handle.linked.cd.symbols)


def human(handle: Any, resolved: Any, sol: Any, diag: Any) -> str:
    cd = handle.linked.cd
    lines = [f"task: {cd.name}: reach {resolved.goal_text}"]
    if resolved.initial_state:
        lines.append("from: " + ", ".join(f"{k} = {_v(v)}"
                                           for k, v in resolved.initial_state.items()))
    if resolved.assumed:  # unconfirmed facts are searched at the value that permits least
        lines.append("not confirmed, so searched at the value no rule reads as permitting: " + ", ".join(
            f"{k} = {_v(v)}" for k, v in resolved.assumed.items()))
    if sol.reachable:
        n = len(sol.actions)
        lines.append(f"reachable: a shortest plan of {n} step{'s' if n != 1 else ''} "
                     "(Fast Downward, astar(blind()), optimal), verified by the checker")
        for i, text in enumerate(sol.steps_text, 1):
            lines.append(f"  {i:>2}. {text}")
        enc = sorted(sol.enforced)
        lines.append("constraints encoded in its PDDL: " + (", ".join(enc) or "none beyond "
                     "the action model's requires")
                     + "; every other rule was checked on the plan by the verifier")
        return "\n".join(lines) + "\n"
    lines.append("unreachable")
    if diag is None or not diag.bare_reachable:
        lines.append("  even the bare action model (only the device's own requires, no rules) "
                     "cannot reach it: no rule is to blame")
        return "\n".join(lines) + "\n"
    bare = diag.bare_plan or []
    lines.append(f"  the bare action model reaches it ({len(bare)} "
                 f"step{'s' if len(bare) != 1 else ''}: "
                 + ", ".join(_step_text(handle, a) for a in bare) + ")")
    if not diag.blocking:
        lines.append("  no set of at most 3 constraints unblocks it")
    else:
        lines.append("  minimal sets of constraints that block it (relaxing every member of "
                     "one set makes it reachable):")
        for w in diag.witnesses:
            lines.append("  - " + ", ".join(w.relaxed))
            lines.append("      then: " + ", ".join(_step_text(handle, a) for a in w.actions))
            for f in w.findings:
                lines.append(f"      step {f.step}: {f.kind} {f.rule}: {f.message}")
    if diag.truncated:
        lines.append("  (the search for blocking sets stopped at its budget; there may be more)")
    core = sorted(sol.core)
    if core:
        lines.append("  proof: with only " + ", ".join(core) + " enforced the explored "
                     "abstraction has no plan, and Fast Downward agrees on its PDDL")
    return "\n".join(lines) + "\n"


def _v(v: Any) -> str:
    from macoplanner.compiler.semantics.values import value_text

    return value_text(v)


def _print_disagreement(e: Any) -> None:
    import sys

    print(f"planner and verifier disagree: {e}", file=sys.stderr)
    print("this is a bug in macoplanner's PDDL encoding; the plan is NOT accepted", file=sys.stderr)
    if e.plan:
        print("planner's plan:", file=sys.stderr)
        for i, a in enumerate(e.plan, 1):
            print(f"  {i}. {a.text()}", file=sys.stderr)
    for f in e.findings:
        print(f"verifier: step {f.step}: {f.kind} {f.rule}: {f.message}", file=sys.stderr)
