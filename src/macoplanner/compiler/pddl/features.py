"""The PDDL state variables of an explored task and the task's goal over them.

Every slot the enforced constraints or the goal depend on and that takes two or more values in
the explored part is a feature (a boolean: one predicate; an enum, a number: one predicate per
value, a merged timer value as `stopped_s_above_900s`); so is the DFA state of each enforced
rule that moves. A slot the goal reads keeps its feature even where it never changes, with a
predicate for the value the goal needs, so an unreachable goal still reads as a condition.
The goal is translated atom by atom (not learned) and checked against the checker's verdict on
every explored state.
"""

from __future__ import annotations

from typing import Any

from macoplanner.compiler.pddl.explore import Exploration
from macoplanner.compiler.pddl.formulas import (
    FALSE,
    TRUE,
    Feature,
    Formula,
    conj,
    disj,
    literal,
    negate,
)
from macoplanner.compiler.pddl.grounding import pddl_name, value_word
from macoplanner.compiler.pddl.learn import Vector
from macoplanner.compiler.semantics.values import fmt_number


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
    from macoplanner.compiler.semantics.conditions import eval3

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
    from macoplanner.compiler.semantics.conditions import eval3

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
        from macoplanner.compiler.semantics.conditions import deps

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
