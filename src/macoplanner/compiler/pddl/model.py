"""An explored task → a PDDL domain and problem (a small in-house AST, printed by `writer`).

The state predicates are the features of `features` (state variables, and each enforced rule's
DFA state as `rule_<name>_q<k>`); variables that never change in the explored part are left
out and listed in the problem's header comment.

Each ground action becomes one PDDL action:

* preconditions: one clause per constraint that forbids the action somewhere — the action
  model's `requires`, safety clauses, parameter limits, Safety FSMs and LTLf rules (a step
  whose label sends the rule's DFA into a dead state) — each with a comment naming the rule id
  and the manual passage; for a `wait` class, where it applies; and, when the exploration
  stopped early, `beyond_horizon` unset (a step into an unexplored state sets it, after
  which only `finish` applies, so no plan acts where the exploration did not look);
* effects: one conditional effect per changed variable and value, automatic transitions
  already folded in (the rollout ran them to their fixpoint), and the DFAs advanced with the
  step's label (action atoms with the PRE-action state atoms).

`finish` reads the terminal position (state atoms only): it requires the task's goal and
every enforced rule's DFA to accept the terminal letter, and sets `finished`, which is the
problem's goal; nothing can happen after `finish`. Action costs make the cheapest plan a
shortest one (ties broken toward shorter waits).

The conditions are learned from the explored states (`learn.separate`): exact on every state a
plan can reach, which is all a planner sees.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from macoplanner.compiler.pddl.explore import Constraint, Exploration
from macoplanner.compiler.pddl.features import features, goal_formula
from macoplanner.compiler.pddl.formulas import (
    TRUE,
    Feature,
    Formula,
    dnf,
    evaluate,
    negate,
    split_size,
)
from macoplanner.compiler.pddl.grounding import pddl_name
from macoplanner.compiler.pddl.learn import Cube, Vector, holds, separate
from macoplanner.compiler.semantics.patterns import match_bits
from macoplanner.compiler.semantics.rollout import rollout
from macoplanner.compiler.semantics.values import fmt_number

#: Above this many operators (the product of the disjunctions in an action's preconditions,
#: which a planner's grounder multiplies out) an action's precondition is written as the
#: disjunction of the states where it is legal instead.
MAX_SPLIT = 64
HORIZON = "beyond_horizon"
#: Every step costs STEP_COST, so the cheapest plan is a shortest one; among those, waits that
#: run to a lower threshold are preferred (a tie-break below STEP_COST / 1000 per step).
STEP_COST = 1_000_000


@dataclass
class Clause:
    comments: list[str]
    formula: Formula


@dataclass
class CondEffect:
    comments: list[str]
    condition: Formula
    adds: list[str]
    dels: list[str]


@dataclass
class PAction:
    name: str
    comments: list[str]
    preconditions: list[Clause]
    effects: list[CondEffect]
    cost: int = 0


@dataclass
class PTask:
    domain: str
    problem: str
    header: list[str]
    predicates: list[tuple[str, str]]  # (name, legend)
    actions: list[PAction]
    init: list[str]
    goal: Formula
    problem_header: list[str] = field(default_factory=list)
    goal_comments: list[str] = field(default_factory=list)
    omitted: list[str] = field(default_factory=list)  # actions never applicable
    idle: list[str] = field(default_factory=list)  # actions that change nothing


# ------------------------------------------------------------------ comments


def source_comment(src: Any) -> str | None:
    if src is None:
        return None
    file, (a, b), quote = src
    where = f"{file}:{a}" if a == b else f"{file}:{a}-{b}"
    return f'{where} "{_one_line(quote)}"' if quote else where


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def constraint_comments(c: Constraint | None, cid: str) -> list[str]:
    if c is None:
        return [cid]
    out = [_one_line(c.text)]
    src = source_comment(c.source)
    if src:
        out.append(src)
    return out


# ------------------------------------------------------------------ the task


def build(ex: Exploration, *, domain: str | None = None, problem: str | None = None,
          note: list[str] | None = None) -> PTask:
    """The PDDL task of an exploration (deterministic: same exploration, same task)."""
    cd = ex.linked.cd
    feats, vectors, fixed = features(ex)
    domains = [len(f.values) for f in feats]
    nodes = ex.nodes
    expanded = [i for i, n in enumerate(nodes) if n.expanded]
    frontier = any(not n.expanded for n in nodes)

    actions: list[PAction] = []
    omitted: list[str] = []
    waits = sorted((g for g in ex.grounds if g.wait is not None),
                   key=lambda g: (g.wait.target if g.wait.target is not None else 0.0, g.name))
    rank = {g.name: min(k + 1, 999) for k, g in enumerate(waits)}
    idle: list[str] = []
    for g, gr in enumerate(ex.grounds):
        pa = _action(ex, g, feats, vectors, domains, expanded)
        if pa is None:
            omitted.append(gr.name)
        elif not pa.effects:  # changes nothing anywhere: no plan needs it
            idle.append(gr.name)
        else:
            pa.cost = STEP_COST + rank.get(gr.name, 0)
            actions.append(pa)
    goal_f = None
    if ex.goal is not None:
        goal_f = goal_formula(ex, feats, ex.goal)
        for k, n in enumerate(nodes):  # the translation must agree with the checker
            if evaluate(goal_f, feats, vectors[k]) != n.goal:
                raise AssertionError(f"{cd.name}: the goal's PDDL translation disagrees with "
                                     "the checker on an explored state")
    actions.append(_finish(ex, feats, vectors, domains, goal_f))

    preds: list[tuple[str, str]] = []
    for f in feats:
        preds.extend(zip(f.preds, f.legend, strict=True))
    if frontier:
        preds.append((HORIZON, "the last step left the explored part of the state space"))
    preds.append(("finished", "the plan has ended (the terminal position was read)"))

    init = []
    v0 = vectors[0]
    for f, k in zip(feats, v0, strict=True):
        if f.boolean:
            if k == 1:
                init.append(f.preds[0])
        else:
            init.append(f.preds[k])

    goal_comments = ["the plan has ended: `finish` requires the task's goal"]
    goal: Formula = ("atom", "finished")
    name = pddl_name(cd.name)
    header = [f"macoplanner: device {cd.name}" + (f" ({cd.title})" if cd.title else ""),
              "generated from the spec's compiled action model, rules and Safety FSMs by "
              "exploring the task's finite abstraction with the verifier's own rollout",
              f"abstract states explored: {len(nodes)}"
              + ("" if not frontier else f" (the exploration stopped early; a step into an "
                 f"unexplored state sets `{HORIZON}`, after which only `finish` applies)"),
              "enforced constraints: " + (", ".join(sorted(ex.enforced)) or "none")
              + " (preconditions of the action model always)"]
    if omitted:
        header.append("never applicable in the explored part: " + ", ".join(omitted))
    if idle:
        header.append("no effect anywhere in the explored part (left out): " + ", ".join(idle))
    header.extend(note or [])
    problem_header = []
    if fixed:
        problem_header.append("unchanged in every explored state: " + ", ".join(
            f"{k} = {_show(v, cd, k)}" for k, v in fixed.items()))
    if ex.numbers.ignored:
        names = [cd.symbols.slots[i].name for i in sorted(ex.numbers.ignored)]
        problem_header.append("not modelled (no enforced constraint or goal depends on them): "
                              + ", ".join(names))
    return PTask(domain or name, problem or f"{name}_task", header, preds, actions, init, goal,
                 problem_header, goal_comments, omitted, idle)


def _show(v: Any, cd: Any, name: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        unit = cd.symbols.slots[cd.symbols.slot_index[name]].unit
        return fmt_number(v) + (f" {unit}" if unit else "")
    return str(v)


def _edge_of(node: Any, g: int) -> Any:
    for e in node.edges:
        if e.ground == g:
            return e
    return None


def _action(ex: Exploration, g: int, feats: list[Feature], vectors: list[Vector],
            domains: list[int], expanded: list[int]) -> PAction | None:
    gr = ex.grounds[g]
    legal: list[int] = []
    not_offered: list[int] = []
    reasons: dict[str, list[int]] = {}
    edges: dict[int, Any] = {}
    for i in expanded:
        e = _edge_of(ex.nodes[i], g)
        if e is None:
            not_offered.append(i)
            continue
        edges[i] = e
        if ex.legal(e):
            legal.append(i)
            continue
        why = {v for v in e.violated if v in ex.enforced}
        why |= {v for v in e.violated if v.startswith("precondition:")}
        for v in sorted(why or {"precondition"}):
            reasons.setdefault(v, []).append(i)
    if not legal:
        return None
    comments = [gr.text] if gr.text else []
    pre: list[Clause] = [Clause([], ("not", ("atom", "finished")))]
    if any(not n.expanded for n in ex.nodes):
        pre.append(Clause([], ("not", ("atom", HORIZON))))
    clauses: list[tuple[list[str], list[Cube]]] = []
    if not_offered:
        cubes = separate(vectors, not_offered, legal, domains)
        clauses.append(([f"where the wait class applies ({gr.text})"], cubes))
    grouped: dict[tuple[int, ...], list[str]] = {}
    for v, states in reasons.items():
        grouped.setdefault(tuple(states), []).append(v)
    for states, ids in sorted(grouped.items(), key=lambda kv: _order(ex, kv[1])):
        cubes = separate(vectors, list(states), legal, domains)
        notes: list[str] = []
        for v in sorted(ids, key=lambda x: _order(ex, [x])):
            notes.extend(_why(ex, v, gr))
        clauses.append((notes, cubes))
    split = 1
    for _, cubes in clauses:
        split *= split_size(cubes, feats)
    if split <= MAX_SPLIT:
        merged: dict[Formula, Clause] = {}
        for notes, cubes in clauses:  # two constraints that forbid the same states: one clause
            f = negate(dnf(feats, cubes))
            if f in merged:
                merged[f].comments.extend(notes)
            else:
                merged[f] = Clause(list(notes), f)
                pre.append(merged[f])
    else:
        notes = ["legal exactly in these states, under:"]
        for n, _ in clauses:
            notes.extend("  " + x for x in n)
        illegal = sorted({i for states in grouped for i in states} | set(not_offered))
        pre.append(Clause(notes, dnf(feats, separate(vectors, legal, illegal, domains))))
    effects = _effects(ex, g, feats, vectors, domains, legal, edges)
    out_of = [i for i in legal if not ex.nodes[edges[i].succ].expanded]
    if out_of:
        inside = [i for i in legal if ex.nodes[edges[i].succ].expanded]
        effects.append(CondEffect(["where the successor lies beyond the explored part"],
                                  dnf(feats, separate(vectors, out_of, inside, domains)),
                                  [HORIZON], []))
    return PAction(gr.name, comments, pre, effects)


def _order(ex: Exploration, ids: list[str]) -> tuple[int, str]:
    rank = {"precondition": 0, "safety": 1, "parameter": 2, "fsm": 3, "ltl": 4}
    c = ex.constraints.get(ids[0])
    return (rank.get(c.kind, 5) if c else 0, ids[0])


def _why(ex: Exploration, cid: str, gr: Any) -> list[str]:
    c = ex.constraints.get(cid)
    out = constraint_comments(c, cid)
    if c is not None and c.kind == "fsm" and gr.action is not None:
        cd = ex.linked.cd
        bits = match_bits(cd.patterns, gr.action, cd.symbols, cd.units)
        f = next(f for f in cd.fsms if f.name == cid)
        allowed = [t.text for t in f.transitions if t.trigger is not None
                   and (bits >> t.trigger) & 1]
        out[0] = (f"fsm {cid}: the mode changes {gr.text} may make: "
                  + ("; ".join(allowed) if allowed else "none"))
    return out


def _effects(ex: Exploration, g: int, feats: list[Feature], vectors: list[Vector],
             domains: list[int], legal: list[int], edges: dict[int, Any]) -> list[CondEffect]:
    out: list[CondEffect] = []
    succ = {i: edges[i].succ for i in legal}
    for fi, f in enumerate(feats):
        changes: dict[int, list[int]] = {}
        for i in legal:
            a, b = vectors[i][fi], vectors[succ[i]][fi]
            if a != b:
                changes.setdefault(b, []).append(i)
        for b, states in sorted(changes.items()):
            others = [i for i in legal if vectors[succ[i]][fi] != b]
            cubes = separate(vectors, states, others, domains)
            if f.boolean:
                adds, dels = ([f.preds[0]], []) if b == 1 else ([], [f.preds[0]])
            else:
                adds = [f.preds[b]]
                dels = [p for k, p in enumerate(f.preds) if k != b]
            out.append(CondEffect(_effect_comments(ex, g, f, states[0], edges),
                                  dnf(feats, cubes), adds, dels))
            assert all(holds(cubes, vectors[i]) for i in states)
    return out


def _effect_comments(ex: Exploration, g: int, f: Feature, i: int, edges: dict[int, Any]
                     ) -> list[str]:
    """What makes the change: the action's own effect and/or automatic transitions (from a
    representative state), or the rule's automaton."""
    if f.kind == "rule":
        return [f"rule {f.name}: its automaton reads this step's label"]
    view = ex.linked.view(False)
    r = rollout(view, [edges[i].action], list(ex.nodes[i].values))
    st = r.steps[0]
    slot = f.index
    why = []
    if st.after_action[slot] != st.before[slot]:
        why.append("the action's effect")
    prev = st.after_action
    for fired in st.autos:  # (auto index, state after it, ...)
        ai, state = fired[0], fired[1]
        if state[slot] != prev[slot]:
            why.append(f"auto {view.autos[ai][2].name}")
        prev = state
    return [f"{f.name}: " + (", then ".join(why) if why else "changes")]


def _finish(ex: Exploration, feats: list[Feature], vectors: list[Vector],
            domains: list[int], goal: Formula | None) -> PAction:
    pre = [Clause([], ("not", ("atom", "finished")))]
    if goal is not None:
        pre.append(Clause(["the task's goal holds in the last state"], goal))
    for name in ex.tracked:
        P = [i for i, n in enumerate(ex.nodes) if name in n.open_rules]
        if not P:
            continue
        N = [i for i, n in enumerate(ex.nodes) if name not in n.open_rules]
        cubes = separate(vectors, P, N, domains)
        notes = [f"rule {name}: its automaton accepts the terminal letter (state atoms only)"]
        notes += constraint_comments(ex.constraints.get(name), name)[1:]
        pre.append(Clause(notes, negate(dnf(feats, cubes))))
    return PAction("finish", ["the end of the plan: the terminal position of the trace"], pre,
                   [CondEffect([], TRUE, ["finished"], [])])


__all__ = ["PAction", "PTask", "build"]
