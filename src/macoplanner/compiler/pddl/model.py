"""An explored task → a PDDL domain and problem (a small in-house AST, printed by `writer`).

State predicates: a boolean variable is one predicate (`voltage_ok`); an enum, a number (one
predicate per value the exploration met, the merged timer values as `stopped_s_above_900s`)
and each enforced rule's DFA state (`rule_<name>_q<k>`) are one-hot groups. Variables that
never change in the explored part are left out of the predicates and listed in the problem's
header comment.

Each ground action becomes one PDDL action:

* preconditions: one clause per constraint that forbids the action somewhere — the action
  model's `requires`, safety clauses, parameter limits, Safety FSMs and LTLf rules (a step
  whose label sends the rule's DFA into a dead state) — each with a comment naming the rule id
  and the manual passage; for a `wait` class, where it applies; and, when the exploration
  stopped early, that the state lies inside the explored part (so no plan can leave it);
* effects: one conditional effect per changed variable and value, automatic transitions
  already folded in (the rollout ran them to their fixpoint), and the DFAs advanced with the
  step's label (action atoms with the PRE-action state atoms).

`finish` reads the terminal position (state atoms only): it requires every enforced rule's
DFA to accept the terminal letter and sets `finished`; the goal is `finished` and the task's
goal condition; nothing can happen after `finish`.

The conditions are learned from the explored states (`learn.separate`): exact on every state a
plan can reach, which is all a planner sees.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from macoplanner.checker.patterns import match_bits
from macoplanner.checker.rollout import rollout
from macoplanner.checker.values import fmt_number
from macoplanner.compiler.pddl.explore import Constraint, Exploration
from macoplanner.compiler.pddl.grounding import pddl_name, value_word
from macoplanner.compiler.pddl.learn import Cube, Vector, holds, separate

Formula = tuple[Any, ...]  # ("and", (..)) ("or", (..)) ("not", f) ("atom", name) ("true",)
TRUE: Formula = ("true",)
FALSE: Formula = ("false",)
#: Above this many operators (the product of the disjunctions in an action's preconditions,
#: which a planner's grounder multiplies out) an action's precondition is written as the
#: disjunction of the states where it is legal instead.
MAX_SPLIT = 64
HORIZON = "beyond_horizon"
#: Every step costs STEP_COST, so the cheapest plan is a shortest one; among those, waits that
#: run to a lower threshold are preferred (a tie-break below STEP_COST / 1000 per step).
STEP_COST = 1_000_000


@dataclass
class Feature:
    """One state variable (or DFA) of the PDDL state with the values the exploration met."""

    kind: str  # "slot" | "rule"
    index: int  # slot index, or position among the tracked rules
    name: str
    values: list[Any]
    preds: list[str]  # one per value (a bool: one predicate, for True)
    legend: list[str]

    @property
    def boolean(self) -> bool:
        return self.kind == "slot" and self.values == [False, True]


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


# ------------------------------------------------------------------ features


def _value_sort_key(v: Any) -> tuple[int, Any]:
    if isinstance(v, bool):
        return (0, v)
    if isinstance(v, int | float):
        return (1, v)
    return (2, str(v))


def features(ex: Exploration) -> tuple[list[Feature], list[Vector], dict[str, Any]]:
    """The PDDL state variables, each explored node as a vector of value indices, and the
    variables that never change (name → value)."""
    cd = ex.linked.cd
    sym = cd.symbols
    feats: list[Feature] = []
    fixed: dict[str, Any] = {}
    slot_feats: list[tuple[int, Feature]] = []
    phantom = _goal_values(ex)
    for i, s in enumerate(sym.slots):
        if i in ex.numbers.ignored:
            continue
        seen = {n.values[i] for n in ex.nodes}
        vals = sorted(seen | phantom.get(i, set()), key=_value_sort_key)
        if len(vals) < 2 and i not in phantom:
            fixed[s.name] = vals[0] if vals else None
            continue
        f = _slot_feature(ex, i, vals, seen)
        feats.append(f)
        slot_feats.append((i, f))
    rule_feats: list[tuple[int, Feature]] = []
    for k, name in enumerate(ex.tracked):
        vals = sorted({n.rules[k] for n in ex.nodes})
        if len(vals) < 2:
            continue
        rt = ex.product.rules[k]
        base = pddl_name("rule", name)
        preds = [f"{base}_q{q}" for q in vals]
        legend = [f"DFA state {q} of rule {name}"
                  + (" (accepting)" if q in rt.accepting else "") for q in vals]
        f = Feature("rule", k, name, vals, preds, legend)
        feats.append(f)
        rule_feats.append((k, f))
    pos = [(i, {v: k for k, v in enumerate(f.values)}) for i, f in slot_feats]
    rpos = [(k, {v: j for j, v in enumerate(f.values)}) for k, f in rule_feats]
    vectors = []
    for n in ex.nodes:
        v = [m[n.values[i]] for i, m in pos] + [m[n.rules[k]] for k, m in rpos]
        vectors.append(tuple(v))
    return feats, vectors, fixed


def _goal_values(ex: Exploration) -> dict[int, set[Any]]:
    """Values the goal needs that no explored state has (so that the goal still reads as a
    condition on named predicates where it is unreachable): one per unsatisfied atom."""
    from macoplanner.checker.conditions import eval3

    out: dict[int, set[Any]] = {}
    if ex.goal is None:
        return out
    sym = ex.linked.cd.symbols
    stack = [ex.goal]
    while stack:
        c = stack.pop()
        if c[0] in ("and", "or"):
            stack.extend(c[1])
        elif c[0] == "not":
            stack.append(c[1])
        elif c[0] == "truth":
            out.setdefault(c[1], set())
            if not any(n.values[c[1]] is True for n in ex.nodes):
                out[c[1]].add(True)
        elif c[0] == "cmp":
            for a, b in ((c[2], c[3]), (c[3], c[2])):
                if a[0] != "slot" or b[0] not in ("const", "slot"):
                    continue
                i = a[1]
                out.setdefault(i, set())
                if b[0] != "const":
                    continue
                s = list(ex.nodes[0].values)
                if any(eval3(c, _with(s, i, n.values[i])) is True for n in ex.nodes):
                    continue
                info = sym.slots[i]
                if info.type == "number":
                    k = b[1]
                    a0, b0 = a[2] or (1.0, 0.0)
                    base = (k - b0) / a0 if a0 else k
                    cands: list[Any] = [base + d for d in (0.0, 1.0, -1.0, 0.5, -0.5)]
                elif info.type == "bool":
                    cands = [True, False]
                else:
                    cands = list(info.values)
                hit = next((v for v in cands if eval3(c, _with(s, i, v)) is True), None)
                if hit is not None:
                    out[i].add(hit)
    return out


def _with(s: list[Any], i: int, v: Any) -> list[Any]:
    t = list(s)
    t[i] = v
    return t


def goal_formula(ex: Exploration, feats: list[Feature], cond: tuple[Any, ...]) -> Formula:
    """The task's goal over the predicates, translated atom by atom (not learned): a
    comparison becomes the feature's values that satisfy it."""
    from macoplanner.checker.conditions import eval3

    by_slot = {f.index: f for f in feats if f.kind == "slot"}
    x0 = list(ex.nodes[0].values)

    def tr(c: tuple[Any, ...]) -> Formula:
        tag = c[0]
        if tag == "const":
            return TRUE if c[1] else FALSE
        if tag == "not":
            return negate(tr(c[1]))
        if tag == "and":
            return conj([tr(x) for x in c[1]])
        if tag == "or":
            return disj([tr(x) for x in c[1]])
        from macoplanner.checker.conditions import deps

        slots = sorted(deps(c))  # a fixed slot (no feature) keeps its one value
        free = [(i, by_slot[i]) for i in slots if i in by_slot]
        if not free:
            return TRUE if eval3(c, x0) is True else FALSE
        if len(free) == 1:
            i, f = free[0]
            assert f is not None
            ok = frozenset(k for k, v in enumerate(f.values) if eval3(c, _with(x0, i, v)))
            if not ok:
                return FALSE
            return TRUE if len(ok) == len(f.values) else literal(f, ok)
        cubes = []
        import itertools

        for combo in itertools.product(*(range(len(f.values)) for _, f in free)):
            s = list(x0)
            for (i, f), k in zip(free, combo, strict=True):
                s[i] = f.values[k]  # type: ignore[union-attr]
            if eval3(c, s) is True:
                cubes.append(conj([literal(f, frozenset({k}))  # type: ignore[arg-type]
                                   for (_, f), k in zip(free, combo, strict=True)]))
        return disj(cubes)

    return tr(cond)


def _slot_feature(ex: Exploration, i: int, vals: list[Any], seen: set[Any]) -> Feature:
    cd = ex.linked.cd
    s = cd.symbols.slots[i]
    base = pddl_name(s.name)
    if vals == [False, True] and s.type == "bool":
        legend = f"{s.name} is true" + ("" if True in seen else " (never in the explored "
                                       "part)")
        return Feature("slot", i, s.name, vals, [base], [legend])
    info = ex.numbers.info.get(i)
    preds, legend = [], []
    for v in vals:
        if s.type == "number":
            unit = f" {s.unit}" if s.unit else ""
            if info is not None and info.merge_above is not None and v == info.representative \
                    and v > info.merge_above:
                if info.merge_above == float("-inf"):
                    preds.append(f"{base}_any")
                    legend.append(f"{s.name}: any value (nothing enforced compares it)")
                else:
                    preds.append(f"{base}_above_{value_word(info.merge_above, s.unit)}")
                    legend.append(f"{s.name} > {fmt_number(info.merge_above)}{unit} (all such "
                                  "values behave alike)")
            else:
                preds.append(f"{base}_is_{value_word(v, s.unit)}")
                legend.append(f"{s.name} == {fmt_number(v)}{unit}")
        elif s.type == "bool":
            preds.append(f"{base}_is_{'true' if v else 'false'}")
            legend.append(f"{s.name} == {'true' if v else 'false'}")
        else:
            preds.append(f"{base}_is_{pddl_name(str(v))}")
            legend.append(f"{s.name} == {v}")
        if v not in seen:
            legend[-1] += " (never in the explored part)"
    return Feature("slot", i, s.name, vals, preds, legend)


# ------------------------------------------------------------------ formulas


def literal(f: Feature, allowed: frozenset[int]) -> Formula:
    """A feature restricted to some values: positive where one value is allowed, otherwise
    the conjunction of the excluded values' negations (no disjunction for a grounder)."""
    if f.boolean:
        return ("atom", f.preds[0]) if allowed == {1} else ("not", ("atom", f.preds[0]))
    if len(allowed) == 1:
        return ("atom", f.preds[next(iter(allowed))])
    excluded = [k for k in range(len(f.values)) if k not in allowed]
    return conj([("not", ("atom", f.preds[k])) for k in excluded])


def conj(parts: list[Formula]) -> Formula:
    out: list[Formula] = []
    for p in parts:
        if p == FALSE:
            return FALSE
        if p == TRUE:
            continue
        out.extend(p[1] if p[0] == "and" else [p])
    if not out:
        return TRUE
    return out[0] if len(out) == 1 else ("and", tuple(out))


def disj(parts: list[Formula]) -> Formula:
    out: list[Formula] = []
    for p in parts:
        if p == TRUE:
            return TRUE
        if p == FALSE:
            continue
        out.extend(p[1] if p[0] == "or" else [p])
    if not out:
        return FALSE
    return out[0] if len(out) == 1 else ("or", tuple(out))


def negate(p: Formula) -> Formula:
    if p == TRUE:
        return FALSE
    if p == FALSE:
        return TRUE
    if p[0] == "not":
        return p[1]
    return ("not", p)


def cube_formula(feats: list[Feature], cube: Cube) -> Formula:
    return conj([literal(feats[f], lit) for f, lit in sorted(cube.items())])


def dnf(feats: list[Feature], cubes: list[Cube]) -> Formula:
    return disj([cube_formula(feats, c) for c in cubes])


def _split_size(cubes: list[Cube], feats: list[Feature]) -> int:
    """How many disjuncts `not (c1 | c2 | ...)` has once pushed into DNF, per cube."""
    n = 1
    for c in cubes:
        k = 0
        for f, lit in c.items():
            fe = feats[f]
            k += 1 if fe.boolean or len(lit) == 1 else len(fe.values) - len(lit)
        n *= max(k, 1)
    return n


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
            if _eval(goal_f, feats, vectors[k]) != n.goal:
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


def _eval(f: Formula, feats: list[Feature], v: Vector) -> bool:
    """A formula on an explored state (its feature vector)."""
    tag = f[0]
    if tag == "true":
        return True
    if tag == "false":
        return False
    if tag == "not":
        return not _eval(f[1], feats, v)
    if tag == "and":
        return all(_eval(x, feats, v) for x in f[1])
    if tag == "or":
        return any(_eval(x, feats, v) for x in f[1])
    name = f[1]
    for k, fe in enumerate(feats):
        if name in fe.preds:
            if fe.boolean:
                return v[k] == 1
            return fe.preds[v[k]] == name
    if name in ("finished", HORIZON):
        return False
    raise KeyError(name)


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
        split *= _split_size(cubes, feats)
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
