"""Propositional formulas over the PDDL state predicates, as small hashable tuples.

A feature is one state variable (or one rule's DFA) with the values the exploration met, as
one predicate per value (a boolean: a single predicate). A literal — a feature restricted to
some values — is written without disjunction where possible (the conjunction of the excluded
values' negations), because a planner's grounder multiplies disjunctive preconditions out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from macoplanner.compiler.pddl.learn import Cube, Vector

Formula = tuple[Any, ...]  # ("and", (..)) ("or", (..)) ("not", f) ("atom", name) ("true",)
TRUE: Formula = ("true",)
FALSE: Formula = ("false",)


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


def split_size(cubes: list[Cube], feats: list[Feature]) -> int:
    """How many disjuncts `not (c1 | c2 | ...)` has once pushed into DNF, per cube."""
    n = 1
    for c in cubes:
        k = 0
        for f, lit in c.items():
            fe = feats[f]
            k += 1 if fe.boolean or len(lit) == 1 else len(fe.values) - len(lit)
        n *= max(k, 1)
    return n


def evaluate(f: Formula, feats: list[Feature], v: Vector) -> bool:
    """A formula on an explored state (its feature vector)."""
    tag = f[0]
    if tag == "true":
        return True
    if tag == "false":
        return False
    if tag == "not":
        return not evaluate(f[1], feats, v)
    if tag == "and":
        return all(evaluate(x, feats, v) for x in f[1])
    if tag == "or":
        return any(evaluate(x, feats, v) for x in f[1])
    name = f[1]
    for k, fe in enumerate(feats):
        if name in fe.preds:
            if fe.boolean:
                return v[k] == 1
            return fe.preds[v[k]] == name
    return False  # a predicate that is no state variable (finished, beyond_horizon)
