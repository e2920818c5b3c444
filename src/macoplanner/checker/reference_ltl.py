"""The reference verifier's LTLf rules: verdicts by the textbook evaluator, earliest violations
by formula progression. Nothing here touches the automata of `compiler.ltlf.dfa`.

Verdict: a complete trace violates a rule iff `compiler.ltlf.reference.holds` says the formula
is false on it (the direct transcription of the semantics).

Earliest violation (DESIGN.md §4): the earliest prefix that no continuation can complete into
a satisfying trace. It is decided by progression (Bacchus & Kabanza, on finite traces):

* the formula is put in negation normal form over U, R, X (strong next), WX (weak next),
  literals and past atoms (F a = true U a, G a = false R a, a W b = b R (a | b));
* a maximal pure-past subformula (Y, O, H, S over atoms and past) is a *past atom*: its value
  at a position follows from the letter and the values at the previous position by the usual
  recurrences (O a = a | Y O a, H a = a & !Y true -> ..., a S b = b | a & Y(a S b));
* after a prefix, what the rest of the trace must satisfy is a positive Boolean combination of
  obligations N(psi) ("a next position exists and psi holds there") and W(psi) ("no next
  position, or psi holds there"), kept as a minimal DNF (canonical for monotone functions);
  the empty rest satisfies it iff some clause has only W obligations;
* the state after a prefix is (residual, past values); a prefix is a violation iff no state
  reachable from its state by further letters (any set of the formula's atoms, since the
  verifier's automata do not know what atoms mean either) accepts the empty rest. There are
  finitely many states, so the search ends.

Past operators over future ones (O(F a)) have no finite past summary: `Unsupported`.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Collection, Sequence
from typing import Any

from macoplanner.compiler.ltlf.reference import holds
from macoplanner.ir_schema import ltlf as ast

Nnf = tuple[Any, ...]
Clause = frozenset[tuple[str, Nnf]]
Dnf = frozenset[Clause]
TRUE: Dnf = frozenset({frozenset()})
FALSE: Dnf = frozenset()

#: States explored in one liveness search before giving up.
SEARCH_LIMIT = 50_000

_PAST = (ast.Yesterday, ast.Once, ast.Historically, ast.Since)
_FUTURE = (ast.Next, ast.WeakNext, ast.Eventually, ast.Always, ast.Until, ast.Release,
           ast.WeakUntil)


class Unsupported(Exception):
    """A formula this reference cannot progress (past over future)."""


class Undecided(Exception):
    """The liveness search exceeded `SEARCH_LIMIT` states."""


def _d_or(a: Dnf, b: Dnf) -> Dnf:
    return _minimal(a | b)


def _d_and(a: Dnf, b: Dnf) -> Dnf:
    if not a or not b:
        return FALSE
    return _minimal(frozenset(x | y for x in a for y in b))


def _minimal(d: frozenset[Clause]) -> Dnf:
    """Drop clauses that contain another clause (absorption)."""
    cs = sorted(d, key=len)
    out: list[Clause] = []
    for c in cs:
        if not any(o <= c for o in out):
            out.append(c)
    return frozenset(out)


class RuleLtl:
    """One rule's formula, ready for verdicts and earliest violations."""

    def __init__(self, formula: ast.Formula) -> None:
        self.formula = formula
        self.atoms = sorted({f.text for f in ast.subformulas(formula) if isinstance(f, ast.Atom)})
        self.past: list[tuple[Any, ...]] = []  # past nodes, children before parents
        self._past_index: dict[ast.Formula, int] = {}
        self._atom_set = frozenset(self.atoms)
        self.nnf = self._nnf(formula, False)
        self._prog: dict[tuple[Nnf, frozenset[str], tuple[bool, ...]], Dnf] = {}
        self._alive: dict[tuple[Dnf, tuple[bool, ...] | None], bool] = {}
        self._letters = [frozenset(c) for n in range(len(self.atoms) + 1)
                         for c in itertools.combinations(self.atoms, n)]

    # -------------------------------------------------------------- normal form

    def _nnf(self, f: ast.Formula, neg: bool) -> Nnf:
        if isinstance(f, ast.Top | ast.Bottom):
            return ("const", isinstance(f, ast.Top) != neg)
        if isinstance(f, ast.Atom):
            return ("lit", f.text, not neg)
        if isinstance(f, ast.Not):
            return self._nnf(f.a, not neg)
        if isinstance(f, _PAST):
            return ("past", self._past_node(f), not neg)
        if isinstance(f, ast.And | ast.Or):
            op = "and" if isinstance(f, ast.And) != neg else "or"
            return (op, self._nnf(f.a, neg), self._nnf(f.b, neg))
        if isinstance(f, ast.Implies):
            return self._nnf(ast.Or(ast.Not(f.a), f.b), neg)
        if isinstance(f, ast.Iff):
            same = ast.Or(ast.And(f.a, f.b), ast.And(ast.Not(f.a), ast.Not(f.b)))
            return self._nnf(same, neg)
        if isinstance(f, ast.Next | ast.WeakNext):
            strong = isinstance(f, ast.Next) != neg
            return ("X" if strong else "WX", self._nnf(f.a, neg))
        if isinstance(f, ast.Eventually):  # true U a;  !F a = false R !a
            a = self._nnf(f.a, neg)
            return ("R", ("const", False), a) if neg else ("U", ("const", True), a)
        if isinstance(f, ast.Always):  # false R a;  !G a = true U !a
            a = self._nnf(f.a, neg)
            return ("U", ("const", True), a) if neg else ("R", ("const", False), a)
        if isinstance(f, ast.Until | ast.Release):
            a, b = self._nnf(f.a, neg), self._nnf(f.b, neg)
            until = isinstance(f, ast.Until) != neg
            return ("U" if until else "R", a, b)
        if isinstance(f, ast.WeakUntil):  # a W b = b R (a | b);  !(a W b) = !b U (!a & !b)
            a, b = self._nnf(f.a, neg), self._nnf(f.b, neg)
            return ("U", b, ("and", a, b)) if neg else ("R", b, ("or", a, b))
        raise TypeError(f"not an LTLf formula: {f!r}")

    def _past_node(self, f: ast.Formula) -> int:
        i = self._past_index.get(f)
        if i is not None:
            return i
        if isinstance(f, _FUTURE):
            raise Unsupported("a past operator over a future one")
        if isinstance(f, ast.Atom):
            node: tuple[Any, ...] = ("atom", f.text)
        elif isinstance(f, ast.Top | ast.Bottom):
            node = ("const", isinstance(f, ast.Top))
        else:
            kids = tuple(self._past_node(c) for c in f.children)
            node = (type(f).__name__, *kids)
        i = self._past_index[f] = len(self.past)
        self.past.append(node)
        return i

    def past_values(self, prev: tuple[bool, ...] | None, letter: Collection[str]
                    ) -> tuple[bool, ...]:
        """Values of every past node at a position, from the letter there and the values at
        the previous position (None at the first position)."""
        cur: list[bool] = []
        for node in self.past:
            tag = node[0]
            if tag == "atom":
                v = node[1] in letter
            elif tag == "const":
                v = node[1]
            elif tag == "Not":
                v = not cur[node[1]]
            elif tag == "And":
                v = cur[node[1]] and cur[node[2]]
            elif tag == "Or":
                v = cur[node[1]] or cur[node[2]]
            elif tag == "Implies":
                v = (not cur[node[1]]) or cur[node[2]]
            elif tag == "Iff":
                v = cur[node[1]] == cur[node[2]]
            elif tag == "Yesterday":
                v = prev is not None and prev[node[1]]
            elif tag == "Once":
                v = cur[node[1]] or (prev is not None and prev[len(cur)])
            elif tag == "Historically":
                v = cur[node[1]] and (prev is None or prev[len(cur)])
            elif tag == "Since":
                v = cur[node[2]] or (cur[node[1]] and prev is not None and prev[len(cur)])
            else:
                raise Unsupported(f"past node {tag}")
            cur.append(v)
        return tuple(cur)

    # -------------------------------------------------------------- progression

    def progress(self, f: Nnf, letter: frozenset[str], pv: tuple[bool, ...]) -> Dnf:
        """What the rest of the trace must satisfy for `f` to hold at this position."""
        key = (f, letter, pv)
        got = self._prog.get(key)
        if got is not None:
            return got
        tag = f[0]
        if tag == "const":
            out = TRUE if f[1] else FALSE
        elif tag == "lit":
            out = TRUE if (f[1] in letter) == f[2] else FALSE
        elif tag == "past":
            out = TRUE if pv[f[1]] == f[2] else FALSE
        elif tag == "and":
            out = _d_and(self.progress(f[1], letter, pv), self.progress(f[2], letter, pv))
        elif tag == "or":
            out = _d_or(self.progress(f[1], letter, pv), self.progress(f[2], letter, pv))
        elif tag == "X":
            out = frozenset({frozenset({("N", f[1])})})
        elif tag == "WX":
            out = frozenset({frozenset({("W", f[1])})})
        elif tag == "U":  # b | a & N(a U b)
            out = _d_or(self.progress(f[2], letter, pv),
                        _d_and(self.progress(f[1], letter, pv),
                               frozenset({frozenset({("N", f)})})))
        else:  # R: b & (a | W(a R b))
            out = _d_and(self.progress(f[2], letter, pv),
                         _d_or(self.progress(f[1], letter, pv),
                               frozenset({frozenset({("W", f)})})))
        self._prog[key] = out
        return out

    def initial(self) -> tuple[Dnf, tuple[bool, ...] | None]:
        """Before the first letter: the formula must hold at a first position."""
        return frozenset({frozenset({("N", self.nnf)})}), None

    def step(self, state: tuple[Dnf, tuple[bool, ...] | None], letter: Collection[str]
             ) -> tuple[Dnf, tuple[bool, ...]]:
        residual, prev = state
        key = frozenset(t for t in letter if t in self._atom_set)
        pv = self.past_values(prev, key)
        out = FALSE
        for clause in residual:
            part = TRUE
            for _kind, psi in clause:  # a next position exists: N and W both progress
                part = _d_and(part, self.progress(psi, key, pv))
                if not part:
                    break
            out = _d_or(out, part)
        return out, pv

    @staticmethod
    def accepts_end(residual: Dnf) -> bool:
        """The empty rest satisfies the residual: a clause of W obligations only."""
        return any(all(kind == "W" for kind, _ in c) for c in residual)

    def alive(self, state: tuple[Dnf, tuple[bool, ...] | None]) -> bool:
        """Some continuation (possibly empty) of the prefix that led here is accepted."""
        got = self._alive.get(state)
        if got is not None:
            return got
        seen = {state}
        queue = deque([state])
        found = False
        while queue and not found:
            s = queue.popleft()
            if self.accepts_end(s[0]) or self._alive.get(s):
                found = True
                break
            for letter in self._letters:
                t = self.step(s, letter)
                if not t[0] or t in seen or self._alive.get(t) is False:
                    continue
                seen.add(t)
                if len(seen) > SEARCH_LIMIT:
                    raise Undecided(f"more than {SEARCH_LIMIT} progression states")
                queue.append(t)
        if found:
            self._alive[state] = True
        else:  # nothing reachable from any seen state accepts: all of them are dead
            for s in seen:
                self._alive[s] = False
        return found

    # -------------------------------------------------------------- the verifier's questions

    def earliest_dead(self, trace: Sequence[Collection[str]]) -> int | None:
        """The first position after which no continuation is accepted, or None."""
        state: tuple[Dnf, tuple[bool, ...] | None] = self.initial()
        for i, letter in enumerate(trace):
            state = self.step(state, letter)
            if not self.alive(state):
                return i
        return None

    def violation(self, trace: Sequence[Collection[str]], complete: bool) -> int | None:
        """The position of the rule's violation on `trace` (None: no violation). A complete
        trace is judged by `holds`; a prefix (the plan stopped early) only by doomed
        prefixes. A violated complete trace that is never doomed is an unmet eventuality:
        its position is the last one."""
        if not trace:
            return None
        dead = self.earliest_dead(trace)
        if not complete:
            return dead
        ok = holds(self.formula, trace)
        state: tuple[Dnf, tuple[bool, ...] | None] = self.initial()
        for letter in trace:
            state = self.step(state, letter)
        if ok != self.accepts_end(state[0]):
            raise AssertionError(f"progression and the reference evaluator disagree on "
                                 f"{ast.to_text(self.formula)}")
        if ok:
            if dead is not None:
                raise AssertionError(f"a satisfied trace has a doomed prefix: "
                                     f"{ast.to_text(self.formula)}")
            return None
        return dead if dead is not None else len(trace) - 1
