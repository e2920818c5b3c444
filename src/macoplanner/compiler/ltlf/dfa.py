"""Minimal DFAs of LTLf formulas, and the queries the checker and lint need.

`compile_dfa(f)` translates by symbolic progression (`translate.py`) and minimizes
(`minimize.py`); the result is complete, minimal and canonical: equivalent formulas give equal
`DFA.structure()`. Transitions are letter decision diagrams (`letters.py`); `guards(state)`
gives them as BDDs of the process-wide guard manager for display and symbolic reasoning.

Letters are sets of the atom texts that are true at a position; atoms outside `dfa.atoms` are
ignored. Traces are non-empty (`ValueError` otherwise): the initial state's own acceptance flag
says nothing about any trace.
"""

from __future__ import annotations

import functools
from collections import deque
from collections.abc import Callable, Collection, Iterable, Sequence

from macoplanner.compiler.ltlf import bdd_backend, letters
from macoplanner.compiler.ltlf.bdd_backend import Function
from macoplanner.compiler.ltlf.letters import DDTable
from macoplanner.compiler.ltlf.minimize import Automaton, minimize
from macoplanner.compiler.ltlf.translate import translate
from macoplanner.ir_schema.ltlf import Formula

Letter = frozenset[str]
Trace = Sequence[Collection[str]]

#: A per-state letter cache is cleared past this many entries (letters with many irrelevant
#: atoms would otherwise grow it without bound; a miss costs one diagram walk).
_CACHE_LIMIT = 1 << 14


def _check_trace(trace: Trace) -> None:
    if len(trace) == 0:
        raise ValueError("LTLf traces are non-empty")


class DFA:
    """A complete minimal DFA over letters (sets of true atom texts)."""

    def __init__(self, a: Automaton, formula: Formula | None = None) -> None:
        self.formula = formula
        self._table = a.table
        self._roots = list(a.roots)
        self._acc = list(a.accepting)
        self.initial: int = a.initial
        self.num_states: int = len(a.roots)
        self.accepting: frozenset[int] = frozenset(s for s, x in enumerate(a.accepting) if x)
        self.atoms: frozenset[str] = a.table.atoms_below(self._roots)
        self._succ: list[list[int] | None] = [None] * self.num_states
        self._dead = self._compute_dead()
        self._cache: list[dict[Collection[str], int]] = [{} for _ in self._roots]
        self._guards: dict[int, dict[int, Function]] = {}

    # -------------------------------------------------------------- structure

    def _compute_dead(self) -> frozenset[int]:
        """States from which no accepting state is reachable.

        In a minimal complete DFA these are all equivalent, hence at most one state: the
        rejecting sink, whose every letter loops back to itself."""
        return frozenset(s for s, r in enumerate(self._roots)
                         if r == ~s and not self._acc[s])

    def successors(self, state: int) -> list[int]:
        """Distinct successor states, in diagram order (computed on first request)."""
        succ = self._succ[state]
        if succ is None:
            succ = self._succ[state] = self._table.leaves(self._roots[state])
        return list(succ)

    def edges(self, state: int) -> list[tuple[int, Letter]]:
        """(successor, a smallest letter leading there) for each successor of `state`."""
        return list(self._table.edges(self._roots[state]))

    def is_accepting(self, state: int) -> bool:
        return self._acc[state]

    def is_dead(self, state: int) -> bool:
        """No trace continuing from `state` is accepted (it is the rejecting sink)."""
        return state in self._dead

    def structure(self) -> tuple[object, ...]:
        """Hashable canonical form: equal for equal languages (the DFA is canonical)."""
        memo: dict[int, object] = {}
        return (self.initial, tuple(self._acc),
                tuple(self._table.structure(r, memo) for r in self._roots))

    def __repr__(self) -> str:
        src = f" of {self.formula}" if self.formula is not None else ""
        return (f"<DFA{src}: {self.num_states} states, {len(self.accepting)} accepting, "
                f"atoms {sorted(self.atoms)}>")

    # -------------------------------------------------------------- running

    def step(self, state: int, letter: Collection[str]) -> int:
        """Successor of `state` on `letter` (a set of true atom texts)."""
        cache = self._cache[state]
        try:
            return cache[letter]  # type: ignore[index]
        except KeyError:
            pass
        except TypeError:  # unhashable letter (a plain set): walk without caching
            return self._table.step(self._roots[state], letter)
        nxt = self._table.step(self._roots[state], letter)
        if len(cache) >= _CACHE_LIMIT:
            cache.clear()
        cache[letter] = nxt  # type: ignore[index]
        return nxt

    def compiled_step(self) -> Callable[[int, Letter], int]:
        """A step function for hot loops: a hit costs one list index and one dict lookup.

        Letters must be hashable (frozensets); the cache is keyed by the whole letter.
        """
        caches = self._cache
        walk = self._table.step
        roots = self._roots

        def step(state: int, letter: Letter) -> int:
            c = caches[state]
            nxt = c.get(letter)
            if nxt is None:
                nxt = walk(roots[state], letter)
                if len(c) >= _CACHE_LIMIT:
                    c.clear()
                c[letter] = nxt
            return nxt

        return step

    def run(self, trace: Trace) -> list[int]:
        """States after each position (len(trace) entries)."""
        _check_trace(trace)
        s = self.initial
        out = []
        for letter in trace:
            s = self.step(s, letter)
            out.append(s)
        return out

    def accepts(self, trace: Trace) -> bool:
        _check_trace(trace)
        s = self.initial
        step = self.step
        for letter in trace:
            s = step(s, letter)
        return self._acc[s]

    def earliest_violation(self, trace: Trace) -> int | None:
        """None if accepted; else the first index after which no continuation is accepted, or
        the last index when the trace is rejected but never doomed (an unmet eventuality)."""
        _check_trace(trace)
        s = self.initial
        dead = self._dead
        for i, letter in enumerate(trace):
            s = self.step(s, letter)
            if s in dead:
                return i
        return None if self._acc[s] else len(trace) - 1

    # -------------------------------------------------------------- language queries

    def shortest_witness(self) -> list[Letter] | None:
        """A shortest accepted trace (letters list only the atoms set true), or None."""
        parent: dict[int, tuple[int, Letter]] = {}
        q: deque[int] = deque()
        for t, letter in self.edges(self.initial):
            if t not in parent:
                parent[t] = (-1, letter)
                q.append(t)
        while q:
            s = q.popleft()
            if self._acc[s]:
                return _path(parent, s)
            for t, letter in self.edges(s):
                if t not in parent:
                    parent[t] = (s, letter)
                    q.append(t)
        return None

    def is_empty(self) -> bool:
        return all(t in self._dead for t in self.successors(self.initial))

    def is_universal(self) -> bool:
        """Every non-empty trace is accepted."""
        seen: set[int] = set()
        q = deque(self.successors(self.initial))
        while q:
            s = q.popleft()
            if s in seen:
                continue
            seen.add(s)
            if not self._acc[s]:
                return False
            q.extend(self.successors(s))
        return True

    def includes(self, other: DFA) -> bool:
        """L(other) is a subset of L(self)."""
        return inclusion_counterexample(other, self) is None

    def guards(self, state: int) -> dict[int, Function]:
        """successor -> guard BDD (in `bdd_backend.guard_manager()`, variables = atom texts).

        The guards of one state partition the letters: they are disjoint and cover all.
        """
        g = self._guards.get(state)
        if g is None:
            g = self._guards[state] = diagram_guards(self._table, self._roots[state])
        return dict(g)

    def guard(self, state: int, target: int) -> Function:
        return self.guards(state).get(target, bdd_backend.guard_manager().false)

    @property
    def bdd(self) -> bdd_backend.BDD:
        """The manager of `guards()`."""
        return bdd_backend.guard_manager()


def _path(parent: dict[int, tuple[int, Letter]], s: int) -> list[Letter]:
    out = []
    while s != -1:
        p, letter = parent[s]
        out.append(letter)
        s = p
    return out[::-1]


def diagram_guards(table: DDTable, ref: int) -> dict[int, Function]:
    """Guard BDD of each leaf below `ref`: the letters whose path ends there."""
    b = bdd_backend.guard_manager()
    with bdd_backend.gc_paused():
        if ref < 0:
            return {~ref: b.true}
        memo: dict[int, dict[int, Function]] = {}
        # children before parents, iteratively (no recursive closure, so no reference cycle
        # keeps BDDs alive past the pause)
        for r, text, lo, hi in table.postorder(ref, memo):
            x = bdd_backend.guard_var(text)
            got: dict[int, Function] = {}
            for t, g in (memo[lo] if lo >= 0 else {~lo: b.true}).items():
                got[t] = ~x & g
            for t, g in (memo[hi] if hi >= 0 else {~hi: b.true}).items():
                got[t] = (got[t] | (x & g)) if t in got else (x & g)
            memo[r] = got
        out = memo[ref]
        memo.clear()
        return out


# ------------------------------------------------------------------ compilation


@functools.lru_cache(maxsize=4096)
def _compile(f: Formula) -> DFA:
    raw = translate(f)
    return DFA(minimize(Automaton(raw.table, raw.roots, raw.accepting, 0)), f)


def compile_dfa(f: Formula | str) -> DFA:
    """The minimal DFA of `f` (a formula or its text). Cached by formula (spans ignored)."""
    if isinstance(f, str):
        from macoplanner.grammar.ltlf import parse_formula

        f = parse_formula(f)
    return _compile(f)


# ------------------------------------------------------------------ two-automaton queries


def _joint_edges(ta: DDTable, ra: int, tb: DDTable, rb: int
                 ) -> list[tuple[tuple[int, int], Letter]]:
    """((succ_a, succ_b), a letter) for each pair of successors the two diagrams reach
    together. Nodes are merged by global atom rank, like a BDD apply."""
    found: dict[tuple[int, int], Letter] = {}
    seen: set[tuple[int, int]] = set()
    rank = letters.rank
    stack: list[tuple[int, int, Letter]] = [(ra, rb, frozenset())]
    while stack:
        x, y, letter = stack.pop()
        if x < 0 and y < 0:
            found.setdefault((~x, ~y), letter)
            continue
        if (x, y) in seen:
            continue
        seen.add((x, y))
        nx = ta.nodes[x] if x >= 0 else None
        ny = tb.nodes[y] if y >= 0 else None
        if ny is None or (nx is not None and rank(nx[0]) <= rank(ny[0])):
            assert nx is not None
            text = nx[0]
            x0, x1 = nx[1], nx[2]
            if ny is not None and ny[0] == text:
                y0, y1 = ny[1], ny[2]
            else:
                y0 = y1 = y
        else:
            text = ny[0]
            y0, y1 = ny[1], ny[2]
            x0 = x1 = x
        stack.append((x1, y1, letter | {text}))
        stack.append((x0, y0, letter))
    return list(found.items())


def _pair_search(a: DFA, b: DFA, bad: Callable[[int, int], bool],
                 prune: Callable[[int, int], bool]) -> list[Letter] | None:
    """Shortest non-empty trace driving (a, b) into a pair with `bad`, BFS over pairs."""
    parent: dict[tuple[int, int], tuple[tuple[int, int] | None, Letter]] = {}
    q: deque[tuple[int, int]] = deque()

    def expand(p: tuple[int, int], src: tuple[int, int] | None) -> list[Letter] | None:
        for t, letter in _joint_edges(a._table, a._roots[p[0]], b._table, b._roots[p[1]]):
            if t in parent or prune(*t):
                continue
            parent[t] = (src, letter)
            if bad(*t):
                out = []
                cur: tuple[int, int] | None = t
                while cur is not None:
                    prev, lt = parent[cur]
                    out.append(lt)
                    cur = prev
                return out[::-1]
            q.append(t)
        return None

    start = (a.initial, b.initial)
    found = expand(start, None)
    while found is None and q:
        p = q.popleft()
        found = expand(p, p)
    return found


def inclusion_counterexample(a: DFA, b: DFA) -> list[Letter] | None:
    """A shortest trace accepted by `a` and rejected by `b` (None iff L(a) is within L(b))."""
    return _pair_search(a, b, lambda x, y: x in a.accepting and y not in b.accepting,
                        lambda x, _y: a.is_dead(x))


def distinguishing_trace(a: DFA, b: DFA) -> list[Letter] | None:
    """A shortest trace on which `a` and `b` disagree, or None if they are equivalent."""
    return _pair_search(a, b, lambda x, y: (x in a.accepting) != (y in b.accepting),
                        lambda x, y: a.is_dead(x) and b.is_dead(y))


def equivalent(a: DFA, b: DFA) -> bool:
    return distinguishing_trace(a, b) is None


def includes(a: DFA, b: DFA) -> bool:
    """L(b) is a subset of L(a)."""
    return inclusion_counterexample(b, a) is None


def compile_all(formulas: Iterable[Formula | str]) -> list[DFA]:
    return [compile_dfa(f) for f in formulas]
