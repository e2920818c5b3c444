"""Language questions about rule DFAs, asked over consistent letters only.

Every question is one breadth-first search over tuples of DFA states (a synchronous product
that is never built): the letters allowed at a step are a BDD (the letter constraint, or a
tighter one at the first position), a component's transitions are its guard BDDs, and a
successor tuple exists when the conjunction of the chosen guards with the allowed letters is
not empty. Components that may not die (the "and" side of a product) are pruned at their
dead state, which keeps the explored part small. Traces are non-empty: the start tuple, before
any letter, is never a goal.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

from macoplanner.compiler.ltlf import DFA, bdd_backend

Goal = Callable[[tuple[int, ...]], bool]

#: Product tuples explored before a search gives up (it then answers "unknown").
SEARCH_LIMIT = 200_000


class SearchLimit(Exception):
    """The product grew past `SEARCH_LIMIT` tuples: the question stays open."""


def search(dfas: Sequence[DFA], first: Any, rest: Any, goal: Goal,
           mortal: Sequence[bool] | None = None) -> list[Any] | None:
    """A shortest trace (one letter BDD per position, each intersected with the allowed
    letters) leading the DFAs into a tuple with `goal`, or None if there is none.

    `first` constrains the first position, `rest` every later one. Components whose `mortal`
    flag is False are pruned at their dead state (default: all are)."""
    # BDD conjunctions here go through dd directly: keep the cyclic GC out of them, as the
    # engine does (see `bdd_backend.gc_paused`).
    with bdd_backend.gc_paused():
        return _search(dfas, first, rest, goal, mortal)


def _search(dfas: Sequence[DFA], first: Any, rest: Any, goal: Goal,
            mortal: Sequence[bool] | None) -> list[Any] | None:
    b = bdd_backend.guard_manager()
    keep_alive = [not m for m in mortal] if mortal is not None else [True] * len(dfas)
    start = tuple(d.initial for d in dfas)
    parent: dict[tuple[int, ...], tuple[tuple[int, ...] | None, Any]] = {}
    queue: deque[tuple[int, ...] | None] = deque([None])
    while queue:
        src = queue.popleft()
        tup = start if src is None else src
        allowed = first if src is None else rest
        for nxt, letter in _successors(dfas, tup, allowed, keep_alive, b):
            if nxt in parent:
                continue
            parent[nxt] = (src, letter)
            if goal(nxt):
                return _path(parent, nxt)
            if len(parent) > SEARCH_LIMIT:
                raise SearchLimit(f"more than {SEARCH_LIMIT} product states")
            queue.append(nxt)
    return None


def _successors(dfas: Sequence[DFA], tup: tuple[int, ...], allowed: Any,
                keep_alive: Sequence[bool], b: Any) -> list[tuple[tuple[int, ...], Any]]:
    partial: list[tuple[Any, tuple[int, ...]]] = [(allowed, ())]
    for d, q, alive in zip(dfas, tup, keep_alive, strict=True):
        grown = []
        for u, part in partial:
            for succ, g in d.guards(q).items():
                if alive and d.is_dead(succ):
                    continue
                w = u & g
                if w != b.false:
                    grown.append((w, (*part, succ)))
        partial = grown
        if not partial:
            return []
    return [(part, u) for u, part in partial]


def _path(parent: dict[tuple[int, ...], tuple[tuple[int, ...] | None, Any]],
          t: tuple[int, ...]) -> list[Any]:
    out = []
    cur: tuple[int, ...] | None = t
    while cur is not None:
        prev, letter = parent[cur]
        out.append(letter)
        cur = prev
    return out[::-1]


# ------------------------------------------------------------------ the questions


def witness(d: DFA, first: Any, rest: Any) -> list[Any] | None:
    """A shortest consistent trace the DFA accepts (None: the language is empty)."""
    return search([d], first, rest, lambda t: t[0] in d.accepting)


def counterexample(d: DFA, first: Any, rest: Any) -> list[Any] | None:
    """A shortest consistent trace the DFA rejects (None: it accepts every one)."""
    return search([d], first, rest, lambda t: t[0] not in d.accepting, mortal=[True])


def joint_witness(dfas: Sequence[DFA], first: Any, rest: Any) -> list[Any] | None:
    """A shortest consistent trace every DFA accepts."""
    return search(dfas, first, rest, lambda t: all(q in d.accepting
                                                   for d, q in zip(dfas, t, strict=True)))


def implied_counterexample(others: Sequence[DFA], d: DFA, letters: Any) -> list[Any] | None:
    """A consistent trace all of `others` accept and `d` rejects (None: `d` is implied)."""
    comps = [*others, d]
    n = len(others)

    def goal(t: tuple[int, ...]) -> bool:
        return t[n] not in d.accepting and all(q in o.accepting
                                                for o, q in zip(others, t, strict=False))

    return search(comps, letters, letters, goal, mortal=[False] * n + [True])
