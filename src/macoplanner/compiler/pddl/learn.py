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
    plist = sorted({tuple(v[f] for f in chosen) for v in pv})
    nlist = sorted({tuple(v[f] for f in chosen) for v in nv})
    pm = _masks(plist, chosen, domains)
    nm = _masks(nlist, chosen, domains)
    full_p = (1 << len(plist)) - 1
    covered = 0
    cubes: list[Cube] = []
    for k, key in enumerate(plist):  # expand the first uncovered projection, repeat
        if covered >> k & 1:
            continue
        lits = _expand(key, chosen, nm, domains)
        cover = full_p
        for j, lit in enumerate(lits):
            cover &= _union(pm[j], lit)
        covered |= cover
        cubes.append({f: lit for f, lit in zip(chosen, lits, strict=True)
                      if len(lit) < domains[f]})
        if covered == full_p:
            break
    return cubes


def _masks(keys: list[Vector], chosen: list[int], domains: Sequence[int]) -> list[list[int]]:
    """masks[j][value]: the keys whose j-th feature has that value, as a bit set."""
    out = [[0] * domains[f] for f in chosen]
    for k, key in enumerate(keys):
        bit = 1 << k
        for j, val in enumerate(key):
            out[j][val] |= bit
    return out


def _union(masks: list[int], lit: frozenset[int]) -> int:
    m = 0
    for v in lit:
        m |= masks[v]
    return m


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


def _expand(key: Vector, chosen: list[int], nm: list[list[int]],
            domains: Sequence[int]) -> list[frozenset[int]]:
    """Widen each literal of the point cube `key` to every value that keeps it clear of N."""
    lits = [frozenset({k}) for k in key]
    for j, f in enumerate(chosen):
        others = -1
        for i, lit in enumerate(lits):
            if i != j:
                others &= _union(nm[i], lit)
        allowed = {v for v in range(domains[f]) if not (others & nm[j][v])} | set(lits[j])
        lits[j] = frozenset(allowed)
    return lits


def holds(cubes: list[Cube], v: Vector) -> bool:
    return any(all(v[f] in lit for f, lit in c.items()) for c in cubes)
