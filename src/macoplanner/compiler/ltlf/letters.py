"""Letter decision diagrams: the transition function of one DFA state as a small ordered DAG.

A *letter* is the set of atom texts true at a trace position. For each state, the successor as
a function of the letter is stored as a reduced ordered decision diagram whose internal nodes
test one atom and whose leaves are successor states. Nodes of all states of an automaton share
one hash-consed table, so the diagram is canonical: two states have the same transition
function iff their roots are equal, once leaves are named consistently. This is what makes
minimization exact, and it is also the fast path: stepping walks at most |atoms| nodes.

References: `ref >= 0` is an internal node index, `ref < 0` is the leaf for state `~ref`.
Atoms are ordered by a process-wide rank (first seen, first ranked), so diagrams of different
automata can be combined node by node (products, inclusion).
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Iterator

from macoplanner.compiler.ltlf import bdd_backend

_RANK: dict[str, int] = {}


def rank(text: str) -> int:
    """Global order of atom `text`; new atoms go last (existing relative order never moves)."""
    r = _RANK.get(text)
    if r is None:
        r = _RANK[text] = len(_RANK)
        bdd_backend.declare_atom(text)  # the guard manager's order is the global order
    return r


def ordered(texts: Iterable[str]) -> list[str]:
    """`texts` sorted by global rank (ranking new ones in the given order)."""
    seen = list(dict.fromkeys(texts))
    for t in seen:
        rank(t)
    return sorted(seen, key=_RANK.__getitem__)


def leaf(state: int) -> int:
    return ~state


class DDTable:
    """Hash-consed nodes `(atom_text, low_ref, high_ref)`, always reduced (low != high)."""

    __slots__ = ("nodes", "unique")

    def __init__(self) -> None:
        self.nodes: list[tuple[str, int, int]] = []
        self.unique: dict[tuple[str, int, int], int] = {}

    def mk(self, text: str, lo: int, hi: int) -> int:
        if lo == hi:
            return lo
        key = (text, lo, hi)
        r = self.unique.get(key)
        if r is None:
            r = self.unique[key] = len(self.nodes)
            self.nodes.append(key)
        return r

    def step(self, ref: int, letter: Collection[str]) -> int:
        nodes = self.nodes
        while ref >= 0:
            text, lo, hi = nodes[ref]
            ref = hi if text in letter else lo
        return ~ref

    def leaves(self, ref: int) -> list[int]:
        """Successor states below `ref`, in diagram order (low before high), no repeats."""
        out: dict[int, None] = {}
        seen: set[int] = set()
        stack = [ref]
        while stack:
            r = stack.pop()
            if r < 0:
                out[~r] = None
                continue
            if r in seen:
                continue
            seen.add(r)
            _, lo, hi = self.nodes[r]
            stack.append(hi)
            stack.append(lo)
        return list(out)

    def edges(self, ref: int) -> Iterator[tuple[int, frozenset[str]]]:
        """(successor, one letter leading there) for each successor; the letter sets only the
        atoms on the path's high branches, so it is the smallest such letter on that path."""
        found: dict[int, frozenset[str]] = {}
        seen: set[int] = set()
        stack: list[tuple[int, frozenset[str]]] = [(ref, frozenset())]
        while stack:
            r, letter = stack.pop()
            if r < 0:
                found.setdefault(~r, letter)
                continue
            if r in seen:
                continue
            seen.add(r)
            text, lo, hi = self.nodes[r]
            stack.append((hi, letter | {text}))
            stack.append((lo, letter))
        yield from found.items()

    def atoms_below(self, refs: Iterable[int]) -> frozenset[str]:
        seen: set[int] = set()
        out: set[str] = set()
        stack = [r for r in refs if r >= 0]
        while stack:
            r = stack.pop()
            if r in seen:
                continue
            seen.add(r)
            text, lo, hi = self.nodes[r]
            out.add(text)
            if lo >= 0:
                stack.append(lo)
            if hi >= 0:
                stack.append(hi)
        return frozenset(out)

    def postorder(self, ref: int, memo: Collection[int]) -> Iterator[tuple[int, str, int, int]]:
        """Nodes below `ref` (>= 0) not yet in `memo`, children first, as `(ref, text, lo,
        hi)`; the caller adds each to `memo` before taking the next. Iterative: diagrams are
        shallow but wide."""
        stack = [ref]
        while stack:
            x = stack[-1]
            if x in memo:
                stack.pop()
                continue
            text, lo, hi = self.nodes[x]
            pending = [c for c in (lo, hi) if c >= 0 and c not in memo]
            if pending:
                stack.extend(pending)
                continue
            stack.pop()
            yield x, text, lo, hi

    def relabel(self, src: DDTable, ref: int, leaf_map: Callable[[int], int],
                memo: dict[int, int]) -> int:
        """Copy `ref` of `src` into self with leaves renamed (reducing where they merge)."""
        if ref < 0:
            return ~leaf_map(~ref)
        r = memo.get(ref)
        if r is None:
            for x, text, lo, hi in src.postorder(ref, memo):
                nlo = ~leaf_map(~lo) if lo < 0 else memo[lo]
                nhi = ~leaf_map(~hi) if hi < 0 else memo[hi]
                memo[x] = self.mk(text, nlo, nhi)
            r = memo[ref]
        return r

    def structure(self, ref: int, memo: dict[int, object]) -> object:
        """Hashable nested form of the diagram below `ref` (for canonical comparisons)."""
        if ref < 0:
            return ~ref
        r = memo.get(ref)
        if r is None:
            text, lo, hi = self.nodes[ref]
            r = memo[ref] = (text, self.structure(lo, memo), self.structure(hi, memo))
        return r
