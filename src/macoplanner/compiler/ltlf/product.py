"""Products of many DFAs: lazy for symbolic questions, lock-step for checking traces.

`LazyProduct` numbers product states as they are reached and never builds more than it is
asked for: `step` advances each component on the letter (no product diagram needed), while
`edges`, emptiness, witnesses and `to_dfa()` merge the components' letter diagrams by atom rank
on demand. Tuples with a dead component ("and") or a universal one ("or") collapse into one
sink, which keeps the reachable part small.

`ProductRunner` is the verifier's fast path: it runs every component on one trace in
lock-step with their cached step functions and records, per component, where it died.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Collection, Iterable, Iterator, Sequence
from typing import Literal

from macoplanner.compiler.ltlf import letters
from macoplanner.compiler.ltlf.dfa import DFA, Letter, Trace, _check_trace
from macoplanner.compiler.ltlf.letters import DDTable
from macoplanner.compiler.ltlf.minimize import Automaton, minimize

Mode = Literal["and", "or"]


def _top_state(d: DFA) -> int | None:
    """The accepting sink (every continuation accepted), if the DFA has one: in a minimal DFA
    it is the accepting state whose every letter loops back to itself."""
    for s in d.accepting:
        if d._roots[s] == ~s:
            return s
    return None


class LazyProduct:
    """The synchronous product of `dfas`, accepting when all ("and") / any ("or") accept."""

    def __init__(self, dfas: Sequence[DFA], mode: Mode = "and") -> None:
        if mode not in ("and", "or"):
            raise ValueError(f"mode must be 'and' or 'or', not {mode!r}")
        if not dfas:
            raise ValueError("product of no automata")
        self.components = list(dfas)
        self.mode: Mode = mode
        self.atoms: frozenset[str] = frozenset().union(*(d.atoms for d in dfas))
        self._top = [_top_state(d) for d in dfas]
        n = len(dfas)
        # the two sinks, as component tuples no real state uses
        self._dead_t: tuple[int, ...] = (-1,) * n
        self._top_t: tuple[int, ...] = (-2,) * n
        self._ids: dict[tuple[int, ...], int] = {}
        self._tuples: list[tuple[int, ...]] = []
        self._cache: list[dict[Collection[str], int]] = []
        self._alive: dict[int, bool] = {}
        self.initial = self._intern(tuple(d.initial for d in dfas))

    # -------------------------------------------------------------- states

    def _normal(self, t: tuple[int, ...]) -> tuple[int, ...]:
        comps = self.components
        dead = [d.is_dead(s) for d, s in zip(comps, t, strict=True)]
        top = [s == u for s, u in zip(t, self._top, strict=True)]
        if self.mode == "and":
            if any(dead):
                return self._dead_t
            if all(top):
                return self._top_t
        else:
            if any(top):
                return self._top_t
            if all(dead):
                return self._dead_t
        return t

    def _intern(self, t: tuple[int, ...]) -> int:
        t = self._normal(t)
        i = self._ids.get(t)
        if i is None:
            i = self._ids[t] = len(self._tuples)
            self._tuples.append(t)
            self._cache.append({})
        return i

    @property
    def explored(self) -> int:
        """Product states numbered so far."""
        return len(self._tuples)

    def component_states(self, state: int) -> tuple[int, ...] | None:
        """Component states, or None for a collapsed sink."""
        t = self._tuples[state]
        return None if t in (self._dead_t, self._top_t) else t

    def is_accepting(self, state: int) -> bool:
        t = self._tuples[state]
        if t == self._dead_t:
            return False
        if t == self._top_t:
            return True
        accs = (s in d.accepting for d, s in zip(self.components, t, strict=True))
        return all(accs) if self.mode == "and" else any(accs)

    def step(self, state: int, letter: Letter) -> int:
        cache = self._cache[state]
        nxt = cache.get(letter)
        if nxt is None:
            t = self._tuples[state]
            if t in (self._dead_t, self._top_t):
                nxt = state
            else:
                nxt = self._intern(tuple(d.step(s, letter)
                                         for d, s in zip(self.components, t, strict=True)))
            cache[letter] = nxt
        return nxt

    def edges(self, state: int) -> list[tuple[int, Letter]]:
        """(successor, a letter leading there) for each successor."""
        return list(self.iter_edges(state))

    def iter_edges(self, state: int) -> Iterator[tuple[int, Letter]]:
        """Successors one at a time, low letters first: the components' diagrams merged by
        atom rank, a branch cut short as soon as it reaches a sink ("and": a component
        died; "or": one became universal). Searches stop as soon as they find what they
        look for, so a product of dozens of rules is never enumerated in full."""
        t = self._tuples[state]
        if t in (self._dead_t, self._top_t):
            yield state, frozenset()
            return
        comps = self.components
        tables = [d._table for d in comps]
        sink_sets = ([d._dead for d in comps] if self.mode == "and" else
                     [frozenset() if u is None else frozenset({u}) for u in self._top])
        sink = self._dead_t if self.mode == "and" else self._top_t
        done: set[int] = set()
        seen: set[tuple[int, ...]] = set()
        rank = letters.rank
        start = tuple(d._roots[s] for d, s in zip(comps, t, strict=True))
        stack: list[tuple[tuple[int, ...], Letter]] = [(start, frozenset())]
        while stack:
            refs, letter = stack.pop()
            if refs in seen:
                continue
            seen.add(refs)
            best = None
            cut = False
            for tb, r, sinks in zip(tables, refs, sink_sets, strict=True):
                if r >= 0:
                    text = tb.nodes[r][0]
                    if best is None or rank(text) < rank(best):
                        best = text
                elif ~r in sinks:
                    cut = True
                    break
            if cut or best is None:
                succ = self._intern(sink if cut else tuple(~r for r in refs))
                if succ not in done:
                    done.add(succ)
                    yield succ, letter
                continue
            lo, hi = _split(tables, refs, best)
            stack.append((hi, letter | {best}))
            stack.append((lo, letter))

    # -------------------------------------------------------------- queries

    def is_dead(self, state: int) -> bool:
        """No continuation from `state` is accepted (exact; searches the product if needed)."""
        t = self._tuples[state]
        if t == self._dead_t:
            return True
        if t == self._top_t:
            return False
        if self.mode == "or":  # a union is empty iff every part is
            return all(d.is_dead(s) for d, s in zip(self.components, t, strict=True))
        got = self._alive.get(state)
        if got is None:
            got = self._reaches_acceptance(state)
            self._alive[state] = got
        return not got

    def _reaches_acceptance(self, start: int) -> bool:
        """Depth-first over lazily generated successors, testing each as it is generated."""
        if self.is_accepting(start):
            return True
        seen = {start}
        stack = [self.iter_edges(start)]
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                stack.pop()
                continue
            s = nxt[0]
            if s in seen or self._alive.get(s) is False:
                continue
            if self.is_accepting(s) or self._alive.get(s):
                return True
            seen.add(s)
            stack.append(self.iter_edges(s))
        return False

    def shortest_witness(self) -> list[Letter] | None:
        """A shortest accepted trace: breadth-first, goal-tested as successors appear."""
        parent: dict[int, tuple[int, Letter]] = {}
        q: deque[int] = deque([self.initial])
        first = True
        while q:
            s = q.popleft()
            for t, letter in self.iter_edges(s):
                if t in parent:
                    continue
                parent[t] = (-1 if first else s, letter)
                if self.is_accepting(t):
                    out = []
                    while t != -1:
                        p, lt = parent[t]
                        out.append(lt)
                        t = p
                    return out[::-1]
                if not self.is_dead_quick(t):
                    q.append(t)
            first = False
        return None

    def is_dead_quick(self, state: int) -> bool:
        """The cheap sufficient test: the state is a collapsed rejecting sink."""
        return self._tuples[state] == self._dead_t

    def is_empty(self) -> bool:
        return self.shortest_witness() is None

    def accepts(self, trace: Trace) -> bool:
        _check_trace(trace)
        s = self.initial
        for letter in trace:
            s = self.step(s, frozenset(letter))
        return self.is_accepting(s)

    def earliest_violation(self, trace: Trace) -> int | None:
        _check_trace(trace)
        s = self.initial
        for i, letter in enumerate(trace):
            s = self.step(s, frozenset(letter))
            if self.is_dead(s):
                return i
        return None if self.is_accepting(s) else len(trace) - 1

    def explore(self, limit: int | None = None) -> int:
        """Number all reachable product states (up to `limit`); returns how many exist."""
        seen = {self.initial}
        q = deque([self.initial])
        while q:
            s = q.popleft()
            for t, _ in self.edges(s):
                if t not in seen:
                    seen.add(t)
                    if limit is not None and len(seen) > limit:
                        raise OverflowError(f"product has more than {limit} states")
                    q.append(t)
        return len(seen)

    def to_dfa(self, limit: int | None = None) -> DFA:
        """The minimal DFA of the product language (explores every reachable state)."""
        self.explore(limit)
        table = DDTable()
        roots = [self._diagram(table, s) for s in range(self.explored)]
        accepting = [self.is_accepting(s) for s in range(self.explored)]
        return DFA(minimize(Automaton(table, roots, accepting, self.initial)))

    def _diagram(self, table: DDTable, state: int) -> int:
        """The product state's letter diagram, built into `table` (leaves = product ids)."""
        t = self._tuples[state]
        if t in (self._dead_t, self._top_t):
            return ~state
        comps = self.components
        tables = [d._table for d in comps]
        rank = letters.rank
        memo: dict[tuple[int, ...], int] = {}

        def go(refs: tuple[int, ...]) -> int:
            r = memo.get(refs)
            if r is not None:
                return r
            best = None
            for tb, x in zip(tables, refs, strict=True):
                if x >= 0:
                    text = tb.nodes[x][0]
                    if best is None or rank(text) < rank(best):
                        best = text
            if best is None:
                r = ~self._intern(tuple(~x for x in refs))
            else:
                lo, hi = _split(tables, refs, best)
                r = table.mk(best, go(lo), go(hi))
            memo[refs] = r
            return r

        return go(tuple(d._roots[s] for d, s in zip(comps, t, strict=True)))


def _split(tables: list[DDTable], refs: tuple[int, ...], text: str
           ) -> tuple[tuple[int, ...], tuple[int, ...]]:
    lo, hi = [], []
    for tb, r in zip(tables, refs, strict=True):
        if r >= 0 and tb.nodes[r][0] == text:
            _, r0, r1 = tb.nodes[r]
            lo.append(r0)
            hi.append(r1)
        else:
            lo.append(r)
            hi.append(r)
    return tuple(lo), tuple(hi)


def product(dfas: Iterable[DFA], mode: Mode = "and") -> LazyProduct:
    """The lazy synchronous product (intersection for "and", union for "or")."""
    return LazyProduct(list(dfas), mode)


class ProductRunner:
    """Run many DFAs on one trace in lock-step; remember where each one died.

    >>> r = ProductRunner([compile_dfa("G !a"), compile_dfa("F b")])  # doctest: +SKIP
    >>> r.run([{"b"}, {"a"}])                                          # doctest: +SKIP
    [1, None]
    """

    def __init__(self, dfas: Sequence[DFA]) -> None:
        self.dfas = list(dfas)
        self._steps = [d.compiled_step() for d in self.dfas]
        self._dead = [d._dead for d in self.dfas]
        self.reset()

    def reset(self) -> None:
        self.states = [d.initial for d in self.dfas]
        self.position = -1
        #: per component: index of the position at which it died, or None
        self.dead_at: list[int | None] = [None] * len(self.dfas)
        #: components that died at the earliest death position (None until one dies)
        self.first_dead: list[int] | None = None
        self._alive = list(range(len(self.dfas)))

    def feed(self, letter: Collection[str]) -> list[int]:
        """Advance every live component; returns the components that died here."""
        key = letter if isinstance(letter, frozenset) else frozenset(letter)
        self.position += 1
        died = []
        still = []
        states, steps, dead = self.states, self._steps, self._dead
        for i in self._alive:
            s = steps[i](states[i], key)
            states[i] = s
            if s in dead[i]:
                self.dead_at[i] = self.position
                died.append(i)
            else:
                still.append(i)
        self._alive = still
        if died and self.first_dead is None:
            self.first_dead = died
        return died

    @property
    def all_dead(self) -> bool:
        return not self._alive

    def verdicts(self) -> list[int | None]:
        """Per component, the earliest violation of the trace fed so far (None: accepted)."""
        if self.position < 0:
            raise ValueError("LTLf traces are non-empty")
        out: list[int | None] = []
        for d, s, dead in zip(self.dfas, self.states, self.dead_at, strict=True):
            if dead is not None:
                out.append(dead)
            else:
                out.append(None if s in d.accepting else self.position)
        return out

    def run(self, trace: Trace) -> list[int | None]:
        """Check a whole trace: per component, its earliest violation (None: accepted).

        Same result as `reset()`, `feed()` for each letter, `verdicts()`, but each component
        runs over the trace on its own and stops where it dies, which is several times faster
        than advancing all of them position by position."""
        _check_trace(trace)
        self.reset()
        letters_ = [x if isinstance(x, frozenset) else frozenset(x) for x in trace]
        last = len(letters_) - 1
        first: int | None = None
        for i, (step, dead) in enumerate(zip(self._steps, self._dead, strict=True)):
            s = self.states[i]
            for pos, letter in enumerate(letters_):
                s = step(s, letter)
                if s in dead:
                    self.dead_at[i] = pos
                    if first is None or pos < first:
                        first = pos
                    break
            self.states[i] = s
        self.position = last
        self._alive = [i for i, d in enumerate(self.dead_at) if d is None]
        if first is not None:
            self.first_dead = [i for i, d in enumerate(self.dead_at) if d == first]
        return self.verdicts()
