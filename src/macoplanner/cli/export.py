"""`macoplanner export pddl --specs DIR --device NAME [--task TASK.json]
[--rules none|safety|all] -o DIR [--format human|json] [--max-states N]`.

Writes `domain.pddl`, `problem.pddl` and `actions.json` (each PDDL action name → the plan step
it stands for, so a plan from any planner can be mapped back to plan.json) into DIR. Without
`--task` the problem starts from the spec's defaults and its goal is only `finished` (any
legal run). `--rules`: `none` = the bare action model (the device's own `requires`), `safety`
= plus safety clauses, parameter limits and Safety FSMs, `all` (default) = plus every LTLf rule.
The files are byte-identical from run to run. Exit 0: written; 2: unusable input (specs, task,
options) with `file:line:col` diagnostics; 3: internal error. Only argparse and the shared
verb layer are imported here.
"""

from __future__ import annotations

import argparse
from typing import Any

from macoplanner.cli.common import ExitCode, add_format

DEFAULT_MAX_STATES = 2_000


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("what", choices=("pddl",), help="what to export (pddl)")
    p.add_argument("--specs", required=True, metavar="DIR", action="append",
                   help="spec folder or file (repeatable)")
    p.add_argument("--device", required=True, metavar="NAME", help="the device to export")
    p.add_argument("--task", metavar="TASK.json",
                   help="initial state and goal (a task.json)")
    p.add_argument("--rules", choices=("none", "safety", "all"), default="all",
                   help="constraints to encode (default: all)")
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="folder for domain.pddl, problem.pddl, actions.json")
    add_format(p, what="summary")
    p.add_argument("--max-states", type=int, default=DEFAULT_MAX_STATES, metavar="N",
                   help=f"explore at most N abstract states (default {DEFAULT_MAX_STATES}); "
                   "beyond, the PDDL marks the unexplored part")
    p.add_argument("--no-cache", action="store_true",
                   help="compile the specs afresh, without the on-disk cache")


def run(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from macoplanner.compiler.pddl import inputs
    from macoplanner.grammar.diagnostics import json_text

    if args.max_states < 1:
        raise inputs.usage("--max-states must be at least 1")
    out_dir = Path(args.output)
    if out_dir.exists() and not out_dir.is_dir():
        raise inputs.usage(f"-o {args.output}: exists and is not a folder")
    handle, resolved = inputs.load(args.specs, args.task, args.device,
                                   use_cache=not args.no_cache)
    written = export(handle, resolved, args.rules, out_dir, max_states=args.max_states)
    if args.format == "json":
        sys.stdout.write(json_text(written, sort_keys=True))
    else:
        sys.stdout.write(_human(written))
    return ExitCode.OK


def export(handle: Any, resolved: Any, rules: str, out_dir: Any, *,
           max_states: int = DEFAULT_MAX_STATES) -> dict[str, Any]:
    """Explore, build and write the PDDL of a resolved task; the summary as a dict."""
    from pathlib import Path

    from macoplanner.compiler.pddl import model, writer
    from macoplanner.compiler.pddl.explore import explore_task, level_ids
    from macoplanner.grammar.diagnostics import json_text

    enforced = level_ids(handle.linked.cd, rules)
    ex = explore_task(handle.linked, resolved.x0, resolved.goal, enforced,
                      stop_at_goal=resolved.goal is not None, max_nodes=max_states,
                      truncate=True, extra_values=handle.extra_values)
    note = [f"rules: {rules}"]
    if resolved.goal_text:
        note.append(f"goal: {resolved.goal_text}")
    if resolved.initial_state:
        note.append("initial state: " + ", ".join(
            f"{k} = {_scalar(v)}" for k, v in sorted(resolved.initial_state.items())))
    task = model.build(ex, note=note)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {"domain.pddl": writer.domain_text(task), "problem.pddl": writer.problem_text(task),
             "actions.json": json_text(action_table(ex, task), sort_keys=True)}
    for name, text in files.items():
        (out / name).write_text(text, encoding="utf-8")
    return {
        "device": handle.name, "rules": rules,
        "domain": str(out / "domain.pddl"), "problem": str(out / "problem.pddl"),
        "actions_file": str(out / "actions.json"),
        "states": len(ex.nodes), "complete": not ex.truncated and ex.complete,
        "truncated": ex.truncated, "actions": len(task.actions),
        "predicates": len(task.predicates), "enforced": sorted(ex.enforced),
        "omitted_actions": task.omitted, "idle_actions": task.idle,
    }


def action_table(ex: Any, task: Any) -> dict[str, Any]:
    """PDDL action name → the plan step it stands for (a wait class: its description)."""
    from macoplanner.compiler.pddl.grounding import pddl_name

    kept = {a.name for a in task.actions}
    out: dict[str, Any] = {"finish": {"end": True}}
    for g in ex.grounds:
        if g.name not in kept:
            continue
        if g.action is None:
            wc = g.wait
            assert wc is not None
            slots = ex.linked.cd.symbols.slots
            entry: dict[str, Any] = {"action": "wait", "until": slots[wc.slot].name,
                                     "mode": wc.mode}
            if wc.peer is not None:
                entry["peer"] = slots[wc.peer].name
            else:
                entry["value"] = wc.target
            out[g.name] = entry
        else:
            a = g.action
            step: dict[str, Any] = {"action": a.primitive}
            if a.target is not None:
                step["target"] = a.target
            if a.value is not None:
                step["value"] = a.value
            if a.seconds is not None:
                step["seconds"] = a.seconds
            out[pddl_name(g.name)] = step
    return out


def _scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def _human(w: dict[str, Any]) -> str:
    lines = [f"wrote {w['domain']} and {w['problem']} ({w['actions']} actions, "
             f"{w['predicates']} predicates; device {w['device']}, rules {w['rules']})",
             f"explored {w['states']} abstract states"
             + ("" if w["complete"] else " (stopped at the goal's depth or the --max-states "
                "cap; the PDDL marks the unexplored part)"),
             f"action names → plan steps: {w['actions_file']}"]
    if w["omitted_actions"]:
        lines.append("never applicable here, left out: " + ", ".join(w["omitted_actions"]))
    if w["idle_actions"]:
        lines.append("no effect here, left out: " + ", ".join(w["idle_actions"]))
    return "\n".join(lines) + "\n"
