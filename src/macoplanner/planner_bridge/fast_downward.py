"""Fast Downward as a proposer: task → PDDL → Fast Downward → plan.json, verified.

The PDDL comes from `compiler.pddl` (the explored abstraction of the task, constraints encoded
as preconditions, rules through their DFAs). Fast Downward — the binary shipped with
`up-fast-downward` — solves it optimally with `astar(blind())`: the tasks are small, blind
search is complete and optimal, and it supports the conditional effects the encoding needs
(LM-cut does not). Its plan is never trusted: it is mapped back through the exploration (each
action must be an explored, legal step) and verified by the checker against every rule of the
spec. A plan that breaks a constraint the PDDL encodes is a disagreement — a bug, raised with
both views; a plan that breaks one the PDDL does not encode yet refines the encoding
(`compiler.pddl.refine`) and the task is solved again.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from macoplanner.compiler.pddl.loading import DeviceHandle
from macoplanner.compiler.pddl.task import ResolvedTask
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.compiler.semantics.values import UNKNOWN
from macoplanner.ir_schema.plan import Plan
from macoplanner.planner_bridge.proposer import Infeasible, ProposalTask
from macoplanner.planner_bridge.refine import Disagreement

if TYPE_CHECKING:
    from macoplanner.planner_bridge.registry import ProposerContext

SEARCH = "astar(blind())"
#: Invariant synthesis (mutex groups) is exponential in conditional effects with disjunctive
#: conditions and buys nothing on tasks this small.
TRANSLATE_OPTIONS = ("--invariant-generation-max-candidates", "0")
TIMEOUT_S = 120.0


class PlannerError(Exception):
    """Fast Downward could not be run, or failed in a way that is not an answer."""


@dataclass
class PlannerRun:
    status: str  # "solved" | "unsolvable" | "failed"
    actions: list[str]
    returncode: int
    seconds: float
    log: str = ""


def driver() -> Path:
    """The Fast Downward driver script shipped with up-fast-downward, found without
    importing the package (its `__init__` loads all of unified-planning: seconds)."""
    import importlib.util

    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise PlannerError("Fast Downward is not installed (pip install 'macoplanner[pddl]')")
    path = Path(next(iter(spec.submodule_search_locations))) / "downward" / "fast-downward.py"
    if not path.is_file():
        raise PlannerError(f"the Fast Downward driver is missing: {path}")
    return path


def run_planner(domain: str, problem: str, *, search: str = SEARCH,
                timeout: float = TIMEOUT_S) -> PlannerRun:
    """Solve a PDDL task with Fast Downward; the plan as a list of action names."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="macoplanner-fd-") as tmp:
        d, p, plan = (os.path.join(tmp, n) for n in ("domain.pddl", "problem.pddl", "plan"))
        Path(d).write_text(domain, encoding="utf-8")
        Path(p).write_text(problem, encoding="utf-8")
        cmd = [sys.executable, str(driver()), "--plan-file", plan, d, p,
               "--translate-options", *TRANSLATE_OPTIONS, "--search-options", "--search",
               search]
        try:
            proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True,
                                  timeout=timeout, check=False)
        except subprocess.TimeoutExpired as e:
            raise PlannerError(f"Fast Downward timed out after {timeout:g} s") from e
        except OSError as e:
            raise PlannerError(f"cannot run Fast Downward: {e}") from e
        seconds = time.perf_counter() - t0
        log = proc.stdout[-4000:] + proc.stderr[-4000:]
        if proc.returncode == 0 and os.path.exists(plan):
            names = []
            for line in Path(plan).read_text(encoding="utf-8").splitlines():
                line = line.strip()
                if line.startswith("(") and line.endswith(")"):
                    names.append(line[1:-1].split()[0].lower())
            return PlannerRun("solved", names, 0, seconds, log)
        if proc.returncode in (10, 11, 12):  # translate / search proved unsolvable, or none
            return PlannerRun("unsolvable", [], proc.returncode, seconds, log)
        return PlannerRun("failed", [], proc.returncode, seconds, log)


@dataclass
class Solution:
    """The answer for one task."""

    reachable: bool
    plan: dict[str, Any] | None = None  # plan.json
    actions: list[Action] = field(default_factory=list)
    steps_text: list[str] = field(default_factory=list)  # each action, with a wait's purpose
    exploration: Any = None  # the final explored abstraction
    task_pddl: Any = None  # model.PTask of the final round
    domain: str = ""
    problem: str = ""
    enforced: frozenset[str] = frozenset()  # constraints the final PDDL encodes
    core: frozenset[str] = frozenset()  # unreachable: constraints that already block it
    rounds: int = 0
    timings: dict[str, float] = field(default_factory=dict)
    planner: PlannerRun | None = None


def _tick(timings: dict[str, float], key: str, t0: float) -> float:
    t = time.perf_counter()
    timings[key] = timings.get(key, 0.0) + (t - t0)
    return t


def solve_task(handle: DeviceHandle, task: ResolvedTask, *, universe: Any = None,
               confirm_unreachable: bool = True, search: str = SEARCH,
               max_nodes: int | None = None) -> Solution:
    """The shortest plan for `task` found by Fast Downward and verified, or the proof that
    there is none (the exploration was exhaustive; Fast Downward agrees on its PDDL)."""
    from macoplanner.compiler.pddl import model, writer
    from macoplanner.compiler.pddl.explore import constraints_of
    from macoplanner.planner_bridge import refine

    linked = handle.linked
    U = frozenset(constraints_of(linked.cd) if universe is None else universe)
    timings: dict[str, float] = {}
    start: frozenset[str] = frozenset()
    rounds = 0
    for _ in range(refine.MAX_ROUNDS):
        t = time.perf_counter()
        out = refine.solve(linked, task.x0, task.goal, U, start=start,
                           extra_values=handle.extra_values,
                           max_nodes=max_nodes or refine.MAX_NODES)
        rounds += out.rounds
        t = _tick(timings, "explore", t)
        ptask = model.build(out.exploration)
        dom, prob = writer.domain_text(ptask), writer.problem_text(ptask)
        t = _tick(timings, "pddl", t)
        if not out.reachable:
            sol = Solution(False, exploration=out.exploration, task_pddl=ptask, domain=dom,
                           problem=prob, enforced=out.enforced, core=out.enforced,
                           rounds=rounds, timings=timings)
            if confirm_unreachable:
                run = run_planner(dom, prob, search=search)
                _tick(timings, "planner", t)
                sol.planner = run
                if run.status == "solved":
                    raise Disagreement(f"{handle.name}: the exploration found no plan, Fast "
                                       f"Downward found {run.actions}", [], [])
                if run.status == "failed":
                    raise PlannerError(f"Fast Downward failed (exit {run.returncode}):\n"
                                       f"{run.log}")
            return sol
        run = run_planner(dom, prob, search=search)
        t = _tick(timings, "planner", t)
        if run.status != "solved":
            raise Disagreement(f"{handle.name}: the exploration found a plan of "
                               f"{len(out.actions or [])} steps, Fast Downward answered "
                               f"{run.status} (exit {run.returncode})", out.actions or [], [])
        actions = follow(out.exploration, run.actions)
        if len(actions) != len(out.actions or []):
            raise Disagreement(f"{handle.name}: Fast Downward's optimal plan has {len(actions)} "
                               f"steps, the exploration's {len(out.actions or [])}", actions, [])
        result = refine.verify_actions(linked, actions, task.x0)
        _tick(timings, "verify", t)
        broken = {f.rule for f in result.findings}
        inside = (broken & out.enforced) | {f.rule for f in result.findings
                                            if f.kind == "precondition"}
        if inside or (task.goal is not None and not refine.holds(task.goal,
                                                                 result.rollout.final)):
            raise Disagreement(f"{handle.name}: the checker rejects Fast Downward's plan for "
                               "constraints its PDDL encodes: "
                               + (", ".join(sorted(inside)) or "the goal is not reached"),
                               actions, result.findings)
        new = broken & U - out.enforced
        if new:  # the planner found another shortest plan that a rule not yet encoded forbids
            start = out.enforced | new
            continue
        _verify_without_assumptions(linked, handle.name, task, actions)
        plan = plan_json(handle, task.initial_state, actions)
        _verify_document(handle, plan, actions)
        texts = describe(out.exploration, run.actions, actions)
        return Solution(True, plan, actions, texts, out.exploration, ptask, dom, prob,
                        out.enforced, rounds=rounds, timings=timings, planner=run)
    raise RuntimeError(f"{handle.name}: constraint refinement did not converge")


def follow(ex: Any, names: list[str]) -> list[Action]:
    """Fast Downward's plan through the exploration: each action must be a legal explored
    step from the state reached, ending with `finish` in a state where the plan may end."""
    index = {g.name: k for k, g in enumerate(ex.grounds)}
    node = 0
    actions: list[Action] = []
    for pos, name in enumerate(names):
        if name == "finish":
            if pos != len(names) - 1 or not ex.finishable(ex.nodes[node]):
                raise Disagreement(f"Fast Downward ends the plan at step {pos + 1} where the "
                                   "exploration does not allow it", actions, [])
            return actions
        g = index.get(name)
        n = ex.nodes[node]
        edge = next((e for e in n.edges if e.ground == g), None)
        if g is None or edge is None or not ex.legal(edge) or edge.succ is None:
            raise Disagreement(f"Fast Downward's step {pos + 1} ({name}) is not a legal explored "
                               "step", actions, [])
        actions.append(edge.action)
        node = edge.succ
    raise Disagreement("Fast Downward's plan does not end with finish", actions, [])


def _verify_document(handle: DeviceHandle, plan: dict[str, Any], actions: list[Action]
                     ) -> None:
    """The plan.json document itself, read back the way `macoplanner check` reads it, must be
    accepted too (this catches any slip in writing values and units)."""
    from macoplanner.checker.verify import Verifier

    report = Verifier(handle.linked.cd).check_plan(plan)
    if report.verdict != "accepted":
        raise Disagreement(f"{handle.name}: the plan is accepted as actions but its plan.json "
                           "is rejected: " + "; ".join(v.message for v in report.violations),
                           actions, [])


def describe(ex: Any, names: list[str], actions: list[Action]) -> list[str]:
    """Each step as text; a wait with the threshold it waits for."""
    by_name = {g.name: g for g in ex.grounds}
    sym = ex.linked.cd.symbols
    out = []
    for name, a in zip(names, actions, strict=False):
        g = by_name.get(name)
        text = a.text(sym)
        if g is not None and g.wait is not None:
            text += f"  ({g.text})"
        out.append(text)
    return out


def plan_json(handle: DeviceHandle, initial_state: dict[str, Any],
              actions: list[Action]) -> dict[str, Any]:
    """Normalized actions → plan.json (docs/formats.md), validated against the schema."""
    sym = handle.linked.cd.symbols
    steps: list[dict[str, Any]] = []
    for a in actions:
        st: dict[str, Any] = {"action": a.primitive}
        if a.primitive == "wait":
            st["seconds"] = _num(a.seconds or 0.0)
        elif a.primitive == "verify":
            st["condition"] = a.condition
        else:
            st["target"] = a.target
            if a.value is not None:
                st["value"] = a.value if isinstance(a.value, str) else _num(a.value)
                c = sym.controls.get(a.target or "")
                unit = c.value_unit(sym.slots) if c is not None else None
                if not isinstance(a.value, str) and unit:
                    st["unit"] = unit
        steps.append(st)
    init = {k: _num(v) if isinstance(v, float) else v for k, v in initial_state.items()}
    doc = {"device": handle.name, "initial_state": init, "steps": steps}
    Plan.model_validate(doc)
    return doc


def _num(v: float) -> float | int:
    return int(v) if float(v).is_integer() and abs(v) < 1e15 else float(v)


class FastDownwardProposer:
    """The symbolic proposer: plans for tasks that state a goal."""

    name = "fast-downward"

    def __init__(self, specs: str | list[str]) -> None:
        self.specs = [specs] if isinstance(specs, str | Path) else list(specs)
        self._handles: dict[str, DeviceHandle] = {}

    def propose(self, task: ProposalTask, evidence: list[Any],
                feedback: str | None) -> Plan | Infeasible:
        from macoplanner.compiler.pddl.explore import AbstractionTooLarge
        from macoplanner.compiler.pddl.loading import load_device
        from macoplanner.compiler.pddl.task import resolve
        from macoplanner.compiler.semantics.plans import InputError

        if task.goal is None:
            return Infeasible("the fast-downward proposer needs a goal (a state to reach); "
                              "the instruction alone does not give one")
        handle = self._handles.get(task.device)
        if handle is None:
            handle = self._handles[task.device] = load_device(self.specs, task.device)
        try:
            resolved = resolve(handle.linked, dict(task.initial_state), task.goal)
        except InputError as e:
            return Infeasible(f"the task cannot be used: {e}")
        try:
            sol = solve_task(handle, resolved)
        except AbstractionTooLarge as e:
            return Infeasible(f"undecided: {e}")
        if not sol.reachable:
            return Infeasible("the goal is unreachable under the spec's rules",
                              {"core": sorted(sol.core)})
        return Plan.model_validate(sol.plan)


def from_context(ctx: ProposerContext) -> FastDownwardProposer:
    return FastDownwardProposer(list(ctx.specs))


def _verify_without_assumptions(linked: Any, device: str, task: ResolvedTask,
                                actions: list[Any]) -> None:
    """The plan must also be accepted with the unconfirmed facts left unknown: the value they
    were searched at is an assumption, and no step may rely on it (fail closed)."""
    if not task.assumed:
        return
    from macoplanner.planner_bridge import refine

    names = [s.name for s in linked.cd.symbols.slots]
    x0 = [UNKNOWN if n in task.assumed else v for n, v in zip(names, task.x0, strict=True)]
    result = refine.verify_actions(linked, actions, x0)
    if result.findings or (task.goal is not None
                           and not refine.holds(task.goal, result.rollout.final)):
        raise Disagreement(f"{device}: the plan relies on {', '.join(sorted(task.assumed))}, "
                           "which the task does not confirm; confirm them in the initial "
                           "state", actions, result.findings)
