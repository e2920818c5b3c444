"""The reachable part of the device's finite abstraction, explored with the checker itself.

A node is a representative state (`abstraction.Numbers.canonical`) together with the state of
every tracked rule's DFA. From each node every ground action is tried with the checker's own
machinery — `rollout` (preconditions, effects, automatic transitions to their fixpoint, safety
clauses, parameter limits), `fsm.replay` (the Safety FSMs) and the rules' DFA product stepped
with the action's label (the action atoms with the PRE-action state atoms) — so an edge is
exactly what the verifier says about that step. An edge whose step breaks an *enforced*
constraint is recorded but not followed; a failed precondition is never followed (the device
refuses; what it does then is not modelled).

Only the enforced constraints shape the abstraction: the state keeps the slots in their cone of
influence (`abstraction.focus`), the DFAs of the enforced rules, and the thresholds of the
conditions involved. What a step violates besides the enforced constraints is computed on the
representative state, so it is only a hint (the verifier has the last word).

Constraint ids are what reports use: rule names, safety clause names, FSM names, parameter
(or range) names, and `precondition:PATTERN` for the action model's own `requires`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from macoplanner.compiler.pddl.abstraction import Numbers, analyse, focus
from macoplanner.compiler.pddl.grounding import Ground, duration, ground_actions, wait_rates
from macoplanner.compiler.semantics import fsm
from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.conditions import NO_ACTION, compile_function
from macoplanner.compiler.semantics.linked import LinkedDevice, Product
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.compiler.semantics.rollout import rollout

#: `--rules`: which kinds of constraint a task enforces.
LEVELS: dict[str, frozenset[str]] = {
    "none": frozenset(),
    "safety": frozenset({"safety", "fsm", "parameter"}),
    "all": frozenset({"safety", "fsm", "parameter", "ltl"}),
}
MAX_NODES = 20_000

Source = tuple[str, tuple[int, int], str | None]


class AbstractionTooLarge(Exception):
    """More abstract states than the cap, where the caller needs all of them."""


@dataclass(frozen=True)
class Constraint:
    """What a report or a PDDL comment says about one constraint."""

    kind: str  # precondition | safety | fsm | parameter | ltl
    id: str
    text: str
    source: Source | None = None


def constraints_of(cd: CompiledDevice) -> dict[str, Constraint]:
    """Every constraint of the device by id, in spec order within each kind."""
    out: dict[str, Constraint] = {}
    for rule in cd.actions:
        reqs = "; ".join(f"requires {r.text}" + (f' else "{r.message}"' if r.message else "")
                         for r in rule.requires)
        if reqs:
            cid = f"precondition:{rule.pattern_text}"
            out[cid] = Constraint("precondition", cid, f"action {rule.pattern_text}: {reqs}",
                                  rule.requires[0].source or rule.source)
    for k in cd.safety:
        out[k.name] = Constraint("safety", k.name, f"safety {k.name}: {k.text}", k.source)
    for f in cd.fsms:
        text = f"fsm {f.name}: " + "; ".join(t.text for t in f.transitions)
        out[f.name] = Constraint("fsm", f.name, text, f.source)
    for lim in cd.limits:
        out.setdefault(lim.rule, Constraint("parameter", lim.rule, lim.text, lim.source))
    for r in cd.rules:
        out[r.name] = Constraint("ltl", r.name, f"rule {r.name} = {r.formula}", r.source)
    return out


def level_ids(cd: CompiledDevice, level: str) -> frozenset[str]:
    """The constraint ids a `--rules` level enforces (preconditions are always enforced)."""
    kinds = LEVELS[level]
    return frozenset(c.id for c in constraints_of(cd).values() if c.kind in kinds)


@dataclass(frozen=True)
class Edge:
    ground: int  # index into `Exploration.grounds`
    action: Action  # with the concrete seconds of a wait
    violated: frozenset[str]  # constraint ids the step breaks (enforced ones exact)
    blocked: bool  # a precondition fails: the step does not exist
    succ: int | None  # successor node, None where the step is not followed


@dataclass
class Node:
    values: tuple[Any, ...]
    rules: tuple[int, ...]  # DFA state of each tracked rule
    pid: int  # product state
    depth: int
    edges: list[Edge] = field(default_factory=list)
    expanded: bool = False
    goal: bool = False
    open_rules: frozenset[str] = frozenset()  # tracked rules the terminal letter leaves open


@dataclass
class Exploration:
    linked: LinkedDevice
    numbers: Numbers
    grounds: list[Ground]
    tracked: list[str]  # rule names whose DFAs are part of the state
    enforced: frozenset[str]  # constraint ids enforced (preconditions always are)
    nodes: list[Node]
    constraints: dict[str, Constraint]
    product: Product
    goal: tuple[Any, ...] | None
    complete: bool = True  # every reachable node was expanded
    truncated: bool = False  # stopped by the node cap

    def legal(self, e: Edge) -> bool:
        return not e.blocked and not (e.violated & self.enforced)

    def finishable(self, n: Node) -> bool:
        return n.goal and not n.open_rules

    def reachable(self) -> bool:
        return any(self.finishable(n) for n in self.nodes)


class _Stepper:
    """One step of the checker, memoized per (state, ground action)."""

    def __init__(self, linked: LinkedDevice, numbers: Numbers, grounds: list[Ground]) -> None:
        self.view = linked.view(False)
        self.numbers = numbers
        self.grounds = grounds
        self.cd = linked.cd
        self.memo: dict[tuple[tuple[Any, ...], int], Any] = {}
        self.rates: dict[tuple[Any, ...], dict[int, float]] = {}

    def action(self, values: tuple[Any, ...], g: int) -> Action | None:
        gr = self.grounds[g]
        if gr.action is not None:
            return gr.action
        assert gr.wait is not None
        rates = self.rates.get(values)
        if rates is None:
            rates = self.rates[values] = wait_rates(self.view, list(values))
        d = duration(gr.wait, list(values), rates, self.numbers, self.cd)
        return None if d is None else Action("wait", seconds=d)

    def step(self, values: tuple[Any, ...], g: int) -> Any:
        """(action, blocked, ids, letter, successor values), or None where `g` does not
        apply (a wait class whose threshold is behind or not approached)."""
        key = (values, g)
        hit = self.memo.get(key, False)
        if hit is not False:
            return hit
        act = self.action(values, g)
        if act is None:
            self.memo[key] = None
            return None
        r = rollout(self.view, [act], list(values))
        blocked = r.stopped is not None
        if not blocked:
            fsm.replay(self.view, r, r.findings)
        ids = frozenset(f.rule for f in r.findings.items)
        succ = None if blocked else tuple(self.numbers.canonical(r.final))
        out = (act, blocked, ids, r.labels[0], succ)
        self.memo[key] = out
        return out


def enforced_roots(cd: CompiledDevice, enforced: frozenset[str], tracked: list[str],
                   goal: tuple[Any, ...] | None) -> tuple[list[tuple[Any, ...]], list[int]]:
    """The conditions (and the range-limited slots) the enforced constraints read: the roots
    of the cone of influence. The action model's own `requires` always count: the device
    refuses a step whatever the rules say."""
    conds = [cd.conds[r.cond] for rule in cd.actions for r in rule.requires]
    slots: list[int] = []
    conds += [cd.conds[k.trigger] for k in cd.safety if k.name in enforced]
    for f in cd.fsms:
        if f.name in enforced:
            conds += [cd.conds[c] for c in f.mode_conds]
            conds += [cd.conds[t.guard] for t in f.transitions if t.guard is not None]
    slots += [lim.slot for lim in cd.limits if lim.rule in enforced]
    by_name = {r.name: r for r in cd.rules}
    for name in tracked:
        for g in by_name[name].atoms:
            atom = cd.atoms[g]
            if atom.kind == "state":
                conds.append(cd.conds[atom.cond])
    if goal is not None:
        conds.append(goal)
    return conds, slots


def explore_task(linked: LinkedDevice, x0: list[Any], goal: tuple[Any, ...] | None,
                 enforced: Iterable[str], *, stop_at_goal: bool = False,
                 max_nodes: int = MAX_NODES, truncate: bool = False,
                 extra_values: dict[str, list[float]] | None = None) -> Exploration:
    """Abstraction, grounding and exploration of one task: reach `goal` (a lowered
    condition; None: any state) from x0 under the `enforced` constraint ids.

    `stop_at_goal`: expand only the layers before the first one with a finishable node (all
    plans of the optimal length stay inside the explored part). `truncate`: at the node cap,
    stop and mark the rest unexpanded instead of raising `AbstractionTooLarge`.
    """
    cd = linked.cd
    enforced = frozenset(enforced)
    tracked = [r.name for r in cd.rules if r.name in enforced]
    roots, slots = enforced_roots(cd, enforced, tracked, goal)
    relevant, conds = focus(cd, roots, slots)
    limits = [(lim.slot, lim.lo, lim.hi) for lim in cd.limits if lim.rule in enforced]
    numbers = analyse(cd, x0, conds, relevant, limits)
    grounds = ground_actions(cd, numbers, extra_values)
    return explore(linked, numbers, grounds, x0, goal, enforced, tracked,
                   stop_at_goal=stop_at_goal, max_nodes=max_nodes, truncate=truncate)


def explore(linked: LinkedDevice, numbers: Numbers, grounds: list[Ground], x0: list[Any],
            goal: tuple[Any, ...] | None, enforced: frozenset[str], tracked: list[str], *,
            stop_at_goal: bool = False, max_nodes: int = MAX_NODES,
            truncate: bool = False) -> Exploration:
    """Breadth-first exploration from x0, deterministic (actions in `grounds` order)."""
    cd = linked.cd
    runtimes = {rt.rule.name: rt for rt in linked.rules}
    product = Product([runtimes[n] for n in tracked])
    stepper = _Stepper(linked, numbers, grounds)
    goal_fn = compile_function(goal) if goal is not None else None
    view = stepper.view
    ex = Exploration(linked, numbers, grounds, list(tracked), enforced, [], constraints_of(cd),
                     product, goal)
    index: dict[tuple[tuple[Any, ...], int], int] = {}
    full = False
    goal_depth: int | None = None

    def intern(values: tuple[Any, ...], pid: int, depth: int) -> int | None:
        nonlocal full, goal_depth
        key = (values, pid)
        i = index.get(key)
        if i is None:
            if len(ex.nodes) >= max_nodes:
                full = True
                return None
            i = index[key] = len(ex.nodes)
            node = Node(values, product.tuples[pid], pid, depth)
            s = list(values)
            node.goal = goal_fn is None or goal_fn(s, NO_ACTION) is True
            term = product.step(pid, view.label(s, NO_ACTION))
            acc = product.accept[term]
            node.open_rules = frozenset(n for k, n in enumerate(tracked) if not (acc >> k) & 1)
            ex.nodes.append(node)
            if ex.finishable(node) and goal_depth is None:
                goal_depth = depth
        return i

    intern(tuple(numbers.canonical(list(x0))), 0, 0)
    i = 0
    while i < len(ex.nodes):
        node = ex.nodes[i]
        i += 1
        if stop_at_goal and goal_depth is not None and node.depth >= goal_depth:
            ex.complete = False
            continue
        dead_before = product.dead[node.pid]
        edges: list[Edge] = []
        for g in range(len(grounds)):
            out = stepper.step(node.values, g)
            if out is None:
                continue
            act, blocked, ids, letter, succ = out
            violated = ids
            npid = node.pid
            if not blocked:
                npid = product.step(node.pid, letter)
                newly = product.dead[npid] & ~dead_before
                if newly:
                    violated = ids | {n for k, n in enumerate(tracked) if (newly >> k) & 1}
            e = Edge(g, act, violated, blocked, None)
            if ex.legal(e):
                assert succ is not None
                j = intern(succ, npid, node.depth + 1)
                if j is None:
                    break
                e = Edge(g, act, violated, False, j)
            edges.append(e)
        if full:
            if not truncate:
                raise AbstractionTooLarge(
                    f"{cd.name}: more than {max_nodes} abstract states under the enforced "
                    "constraints")
            ex.complete = False
            ex.truncated = True
            break
        node.edges = edges
        node.expanded = True
    return ex


def shortest_path(ex: Exploration) -> tuple[list[Edge], int] | None:
    """A shortest legal path from the initial node to a finishable node (breadth first) and
    that node: the reference answer Fast Downward's optimal plans are compared with."""
    if not ex.nodes:
        return None
    prev: dict[int, tuple[int, Edge] | None] = {0: None}
    queue = [0]
    k = 0
    while k < len(queue):
        n = queue[k]
        k += 1
        if ex.finishable(ex.nodes[n]):
            path: list[Edge] = []
            cur = n
            while (link := prev[cur]) is not None:
                cur, e = link
                path.append(e)
            return path[::-1], n
        for e in ex.nodes[n].edges:
            if e.succ is not None and e.succ not in prev:
                prev[e.succ] = (n, e)
                queue.append(e.succ)
    return None
