"""Compact conditions over the state predicates that separate two sets of explored states.

The PDDL of a task says, for each action, where it is forbidden and what it changes. Both are
facts about the explored abstract states (`explore`): the states where a constraint forbids
the action, the states where it sets `engine` to STOPPED. `separate(P, N)` finds a small
formula true on every state of P and false on every state of N (states in neither are don't
cares: unreachable, or already excluded by another condition), as a disjunction of cubes:

1. choose a few features greedily until no state of P agrees with a state of N on all of them
   (always possible: two explored states differ somewhere);
2. one cube per distinct projection of P, each literal widened to every value that keeps the
   cube clear of N;
3. keep a small subset of cubes that still covers P.

A feature is a state variable (or a rule's DFA state) with its explored values; a literal is
a feature and a set of allowed value indices.
"""

from __future__ import annotations

from collections.abc import Sequence

Cube = dict[int, frozenset[int]]  # feature → allowed value indices (absent: any)
Vector = tuple[int, ...]


def separate(vectors: Sequence[Vector], P: Sequence[int], N: Sequence[int],
             domains: Sequence[int], order: Sequence[int] | None = None) -> list[Cube]:
    """Cubes whose disjunction holds on every vector of P and on none of N (indices into
    `vectors`); `domains[f]` is the number of values of feature f."""
    if not P:
        return []
    if not N:
        return [{}]
    feats = list(order) if order is not None else list(range(len(domains)))
    pv = sorted({vectors[i] for i in P})
    nv = sorted({vectors[i] for i in N})
    chosen = _choose(pv, nv, feats)
    nproj = {tuple(v[f] for f in chosen) for v in nv}
    cubes: list[Cube] = []
    seen: set[Vector] = set()
    for v in pv:
        key = tuple(v[f] for f in chosen)
        if key in seen:
            continue
        seen.add(key)
        cubes.append(_expand(key, chosen, nproj, domains))
    return _cover(cubes, pv, chosen)


def _choose(pv: list[Vector], nv: list[Vector], feats: list[int]) -> list[int]:
    """Features, greedily, until P and N projections are disjoint."""
    chosen: list[int] = []
    groups: list[tuple[list[Vector], list[Vector]]] = [(pv, nv)]
    while groups:
        best = None
        best_score = None
        for f in feats:
            if f in chosen:
                continue
            score = 0
            for gp, gn in groups:
                nvals = {v[f] for v in gn}
                score += sum(1 for v in gp if v[f] in nvals)
            if best_score is None or score < best_score:
                best, best_score = f, score
                if score == 0:
                    break
        if best is None:  # identical vectors in P and N: cannot happen for explored states
            raise ValueError("the two sets of states cannot be told apart")
        chosen.append(best)
        refined: list[tuple[list[Vector], list[Vector]]] = []
        for gp, gn in groups:
            byp: dict[int, list[Vector]] = {}
            for v in gp:
                byp.setdefault(v[best], []).append(v)
            byn: dict[int, list[Vector]] = {}
            for v in gn:
                byn.setdefault(v[best], []).append(v)
            for val, sub in byp.items():
                if val in byn:
                    refined.append((sub, byn[val]))
        groups = refined
    return chosen


def _matches(cube: list[frozenset[int]], key: Vector) -> bool:
    return all(k in lit for lit, k in zip(cube, key, strict=True))


def _expand(key: Vector, chosen: list[int], nproj: set[Vector],
            domains: Sequence[int]) -> Cube:
    lits = [frozenset({k}) for k in key]
    for j, f in enumerate(chosen):
        allowed = set(lits[j])
        for val in range(domains[f]):
            if val in allowed:
                continue
            trial = lits[:j] + [frozenset({val})] + lits[j + 1:]
            if not any(_matches(trial, n) for n in nproj):
                allowed.add(val)
        lits[j] = frozenset(allowed)
    return {f: lit for f, lit in zip(chosen, lits, strict=True) if len(lit) < domains[f]}


def _cover(cubes: list[Cube], pv: list[Vector], chosen: list[int]) -> list[Cube]:
    """A small set of cubes covering every vector of P (greedy set cover)."""
    unique: list[Cube] = []
    for c in cubes:
        if c not in unique:
            unique.append(c)
    covers = [{i for i, v in enumerate(pv) if all(v[f] in lit for f, lit in c.items())}
              for c in unique]
    left = set(range(len(pv)))
    out: list[Cube] = []
    while left:
        k = max(range(len(unique)), key=lambda j: (len(covers[j] & left), -j))
        if not covers[k] & left:  # cannot happen: each vector's own cube covers it
            raise ValueError("cover failed")
        out.append(unique[k])
        left -= covers[k]
    return out


def holds(cubes: list[Cube], v: Vector) -> bool:
    return any(all(v[f] in lit for f, lit in c.items()) for c in cubes)
