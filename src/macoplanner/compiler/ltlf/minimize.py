"""Minimization to THE minimal DFA of a language of non-empty traces.

LTLf traces are non-empty, so whether the initial state accepts (the empty word) is free.
Among the DFAs that agree on every non-empty trace there are exactly two minimal candidates,
min(L) and min(L + {eps}); we return the smaller and, on a tie, min(L). That choice depends
only on the language, so equivalent formulas get isomorphic automata (and, with the
canonical numbering below, equal ones). It also never exceeds MONA's automaton, which fixes
the empty word one way or the other.

Refinement is Moore's algorithm on the letter diagrams: a state's signature is its
diagram with leaves replaced by current blocks, hash-consed and reduced, so two states get
the same signature iff they have the same block-level transition function, exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

from macoplanner.compiler.ltlf.letters import DDTable


@dataclass
class Automaton:
    """Complete DFA over letter diagrams."""

    table: DDTable
    roots: list[int]
    accepting: list[bool]
    initial: int


def reachable(a: Automaton, start: int) -> list[int]:
    """States reachable from `start` (including it), in canonical order: breadth-first over
    states, each state's successors in low-first depth-first order of its diagram.

    Diagram nodes are visited once overall: a node seen before only leads to states already
    numbered, so skipping it changes nothing in the order, which therefore depends on the
    transition functions only, not on how the table shares nodes.
    """
    order = [start]
    seen_states = {start}
    seen_nodes: set[int] = set()
    nodes = a.table.nodes
    roots = a.roots
    i = 0
    while i < len(order):
        stack = [roots[order[i]]]
        i += 1
        while stack:
            r = stack.pop()
            if r < 0:
                t = ~r
                if t not in seen_states:
                    seen_states.add(t)
                    order.append(t)
            elif r not in seen_nodes:
                seen_nodes.add(r)
                _, lo, hi = nodes[r]
                stack.append(hi)
                stack.append(lo)
    return order


def _moore(table: DDTable, roots: list[int], accepting: list[bool]) -> list[int]:
    """Coarsest partition compatible with acceptance and transitions (block per state)."""
    block = [1 if a else 0 for a in accepting]
    if len(set(block)) == 1:
        block = [0] * len(block)
    count = len(set(block))
    nodes = table.nodes
    while True:
        sig = [0] * len(nodes)
        interned: dict[tuple[str, int, int], int] = {}
        for idx, (text, lo, hi) in enumerate(nodes):
            slo = ~block[~lo] if lo < 0 else sig[lo]
            shi = ~block[~hi] if hi < 0 else sig[hi]
            if slo == shi:
                sig[idx] = slo
            else:
                key = (text, slo, shi)
                v = interned.get(key)
                if v is None:
                    v = interned[key] = len(interned)
                sig[idx] = v
        keys: dict[tuple[int, int], int] = {}
        new = []
        for s, r in enumerate(roots):
            k = (block[s], ~block[~r] if r < 0 else sig[r])
            b = keys.get(k)
            if b is None:
                b = keys[k] = len(keys)
            new.append(b)
        block = new
        if len(keys) == count:
            return block
        count = len(keys)


def minimize(a: Automaton) -> Automaton:
    """The canonical minimal complete DFA agreeing with `a` on all non-empty traces."""
    # A fresh, unreachable copy of the initial state that rejects the empty word: the automaton
    # then recognises exactly L (without eps), whatever a's initial flag said.
    n = len(a.roots)
    roots = [*a.roots, a.roots[a.initial]]
    accepting = [*a.accepting, False]
    live = set(reachable(Automaton(a.table, roots, accepting, n), n))
    block = _moore(a.table, roots, accepting)
    init_block = block[n]
    # min(L + {eps}) is smaller iff the initial block holds no other reachable state and some
    # accepting block has the same transitions: that block's language is L + {eps}.
    if sum(1 for s in live if block[s] == init_block) == 1:
        target = _same_transitions(a.table, roots, accepting, block, n, live)
        if target is not None:
            init_block = target
    rep: dict[int, int] = {}
    for s in sorted(live):
        rep.setdefault(block[s], s)
    q = DDTable()
    memo: dict[int, int] = {}
    qroots: dict[int, int] = {}
    qacc: dict[int, bool] = {}
    for b, s in rep.items():
        qroots[b] = q.relabel(a.table, roots[s], block.__getitem__, memo)
        qacc[b] = accepting[s]
    nb = max(block) + 1
    full_roots = [qroots.get(b, ~b) for b in range(nb)]
    full_acc = [qacc.get(b, False) for b in range(nb)]
    return canonical(Automaton(q, full_roots, full_acc, init_block))


def _same_transitions(table: DDTable, roots: list[int], accepting: list[bool],
                      block: list[int], init: int, live: set[int]) -> int | None:
    """An accepting reachable block whose block-level transitions equal the initial state's."""
    tmp = DDTable()
    memo: dict[int, int] = {}
    want = tmp.relabel(table, roots[init], block.__getitem__, memo)
    done: set[int] = set()
    for s in live:
        b = block[s]
        if s == init or b in done or not accepting[s]:
            continue
        done.add(b)
        if tmp.relabel(table, roots[s], block.__getitem__, memo) == want:
            return b
    return None


def canonical(a: Automaton) -> Automaton:
    """Renumber reachable states in BFS order from the initial state (successors in diagram
    order), dropping unreachable ones; equal languages then give identical automata."""
    order = reachable(a, a.initial)
    index = {s: i for i, s in enumerate(order)}
    t = DDTable()
    memo: dict[int, int] = {}
    roots = [t.relabel(a.table, a.roots[s], index.__getitem__, memo) for s in order]
    return Automaton(t, roots, [a.accepting[s] for s in order], 0)
