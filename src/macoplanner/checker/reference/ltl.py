"""The reference verifier's LTLf rules: where a trace violates a rule, and whether for good.

A trace is a list of letters, each the set of atom texts true at its position. Nothing here
touches the automata of the optimized verifier.

**Verdict.** A trace violates a rule iff the textbook evaluator `compiler.ltlf.reference.holds`
says the formula is false on it.

**Earliest violation** (docs/checker.md): the first position i such that the prefix up to i
is *doomed*: no continuation v (possibly empty; each letter any set of the formula's atoms,
since the optimized verifier's automata do not know what atoms mean either) makes prefix·v
satisfy the formula. A complete trace that violates a rule but has no doomed prefix leaves
an eventuality open: it is violated at its last position.

*Why not the textbook evaluator over bounded continuations.* It would be sound only with a
bound on the shortest satisfying continuation, and the only general bound is the size of the
formula's automaton, doubly exponential in the formula (n atoms can count to 2^n); each
length l also has 2^(atoms * l) continuations: with the shipped rules' 7 atoms, l = 3 is
already two million evaluations per prefix. So doomed prefixes are decided by the smallest
correct formula progression (Bacchus & Kabanza, on finite traces) over the formula's own
syntax tree:

* the formula is put in negation normal form (`nnf`): negation only on atoms and on maximal
  pure-past subformulas, F, G, W, ->, <-> rewritten into U, R (and X, WX, &, |);
* a pure-past subformula is a literal whose value at a position follows from the letter
  there and the values at the previous one: the textbook definitions read one position at a
  time (`past_values`; O a = a | Y(O a), H a = a & !Y(!H a), a S b = b | a & Y(a S b));
* what the rest of the trace must still satisfy is a set of *clauses* (any one suffices),
  each a set of obligations X psi ("a next position exists and psi holds there") or WX psi
  ("if a next position exists, psi holds there") (`progress`; a U b = b | a & X(a U b),
  a R b = b & (a | WX(a R b))); the empty rest satisfies a clause iff it has only WX;
* the obligations are subformulas of the normal form, so finitely many (clause, past values)
  pairs are reachable: the search over continuations (`alive`) ends, and it is exhaustive.

A trace on which `holds` is true has no doomed prefix (it is itself a continuation of each of
them), so progression only runs on violated rules; there, a complete trace must not be
accepted by progression either, which is asserted.

Past operators over future ones (O(F a)) have no such one-position summary: `Unsupported`.
"""

from __future__ import annotations

import itertools
from collections.abc import Collection, Sequence

from macoplanner.compiler.ltlf.reference import holds
from macoplanner.ir_schema import ltlf as ast

Letter = Collection[str]
Clause = frozenset[ast.Formula]  # of Next / WeakNext obligations, all to be met
Clauses = frozenset[Clause]  # any one of them to be met
PastValues = frozenset[ast.Formula]  # the past subformulas true at a position
TRUE: Clauses = frozenset({frozenset()})
FALSE: Clauses = frozenset()

_PAST = (ast.Yesterday, ast.Once, ast.Historically, ast.Since)
_FUTURE = (ast.Next, ast.WeakNext, ast.Eventually, ast.Always, ast.Until, ast.Release,
           ast.WeakUntil)


class Unsupported(Exception):
    """A formula with a past operator over a future one."""


class LtlRule:
    """One rule's formula with what deciding its violations needs: its normal form, its
    atoms, its past subformulas (children first) and every letter over its atoms."""

    def __init__(self, formula: ast.Formula) -> None:
        self.formula = formula
        self.nnf = nnf(formula)
        subs = list(ast.subformulas(formula))  # each once, children before parents
        self.atoms = [f for f in subs if isinstance(f, ast.Atom)]
        inside_past = {g for f in subs if isinstance(f, _PAST) for g in ast.subformulas(f)}
        self.past = [f for f in subs if f in inside_past]
        texts = sorted({a.text for a in self.atoms})
        self.letters = [frozenset(c) for n in range(len(texts) + 1)
                        for c in itertools.combinations(texts, n)]

    def violation(self, trace: Sequence[Letter], complete: bool) -> tuple[int, bool] | None:
        """(position, doomed) of the rule's violation on `trace`, None if there is none. A
        prefix (`complete` False: the plan stopped early) is judged only by doomed
        prefixes."""
        if not trace or holds(self.formula, trace):
            return None
        clauses: Clauses = frozenset({frozenset({ast.Next(self.nnf)})})
        pv: PastValues | None = None
        for i, letter in enumerate(trace):
            clauses, pv = self.step(clauses, pv, letter)
            if not self.alive(clauses, pv):
                return i, True
        if not complete:
            return None
        if any(accepts_end(c) for c in clauses):
            raise AssertionError(f"progression accepts a trace the textbook evaluator "
                                 f"rejects: {ast.to_text(self.formula)}")
        return len(trace) - 1, False

    def step(self, clauses: Clauses, prev: PastValues | None, letter: Letter
             ) -> tuple[Clauses, PastValues]:
        """Read one more position: every obligation of a clause must hold there."""
        pv = past_values(self.past, prev, letter)
        out: set[Clause] = set()
        for clause in clauses:
            met = TRUE
            for obligation in clause:
                (psi,) = obligation.children
                met = _both(met, progress(psi, letter, pv))
            out |= met
        return frozenset(out), pv

    def alive(self, clauses: Clauses, pv: PastValues) -> bool:
        """Some continuation, possibly empty, meets one of the clauses: every (clause, past
        values) pair reachable by letters over the formula's atoms is tried."""
        seen = {(c, pv) for c in clauses}
        todo = list(seen)
        while todo:
            clause, prev = todo.pop()
            if accepts_end(clause):
                return True
            for letter in self.letters:
                nxt, now = self.step(frozenset({clause}), prev, letter)
                for c in nxt:
                    if (c, now) not in seen:
                        seen.add((c, now))
                        todo.append((c, now))
        return False


def accepts_end(clause: Clause) -> bool:
    """The empty rest meets the clause: it asks for no next position."""
    return all(isinstance(o, ast.WeakNext) for o in clause)


def nnf(f: ast.Formula, neg: bool = False) -> ast.Formula:
    """`f` (negated if `neg`) in negation normal form over U, R, X, WX, &, |, literals."""
    match f:
        case ast.Top() | ast.Bottom():
            return ast.Top() if isinstance(f, ast.Top) != neg else ast.Bottom()
        case ast.Atom():
            return ast.Not(f) if neg else f
        case ast.Not(a=a):
            return nnf(a, not neg)
        case ast.Yesterday() | ast.Once() | ast.Historically() | ast.Since():
            if any(isinstance(g, _FUTURE) for g in ast.subformulas(f)):
                raise Unsupported(f"a past operator over a future one: {ast.to_text(f)}")
            return ast.Not(f) if neg else f
        case ast.And(a=a, b=b):
            return (ast.Or if neg else ast.And)(nnf(a, neg), nnf(b, neg))
        case ast.Or(a=a, b=b):
            return (ast.And if neg else ast.Or)(nnf(a, neg), nnf(b, neg))
        case ast.Implies(a=a, b=b):
            return nnf(ast.Or(ast.Not(a), b), neg)
        case ast.Iff(a=a, b=b):
            return nnf(ast.Or(ast.And(a, b), ast.And(ast.Not(a), ast.Not(b))), neg)
        case ast.Next(a=a):
            return (ast.WeakNext if neg else ast.Next)(nnf(a, neg))
        case ast.WeakNext(a=a):
            return (ast.Next if neg else ast.WeakNext)(nnf(a, neg))
        case ast.Eventually(a=a):  # true U a
            return nnf(ast.Until(ast.Top(), a), neg)
        case ast.Always(a=a):  # false R a
            return nnf(ast.Release(ast.Bottom(), a), neg)
        case ast.Until(a=a, b=b):  # !(a U b) = !a R !b
            return (ast.Release if neg else ast.Until)(nnf(a, neg), nnf(b, neg))
        case ast.Release(a=a, b=b):
            return (ast.Until if neg else ast.Release)(nnf(a, neg), nnf(b, neg))
        case ast.WeakUntil(a=a, b=b):  # a W b = b R (a | b)
            return nnf(ast.Release(b, ast.Or(a, b)), neg)
    raise TypeError(f"not an LTLf formula: {f!r}")


def past_values(past: Sequence[ast.Formula], prev: PastValues | None, letter: Letter
                ) -> PastValues:
    """The past subformulas (`past`: children before parents) true at a position, from its
    letter and those true at the previous position (None at the first)."""
    now: set[ast.Formula] = set()

    def was(g: ast.Formula) -> bool:
        return prev is not None and g in prev

    for g in past:
        match g:
            case ast.Top():
                value = True
            case ast.Bottom():
                value = False
            case ast.Atom(text=text):
                value = text in letter
            case ast.Not(a=a):
                value = a not in now
            case ast.And(a=a, b=b):
                value = a in now and b in now
            case ast.Or(a=a, b=b):
                value = a in now or b in now
            case ast.Implies(a=a, b=b):
                value = a not in now or b in now
            case ast.Iff(a=a, b=b):
                value = (a in now) == (b in now)
            case ast.Yesterday(a=a):
                value = was(a)
            case ast.Once(a=a):
                value = a in now or was(g)
            case ast.Historically(a=a):
                value = a in now and (prev is None or g in prev)
            case ast.Since(a=a, b=b):
                value = b in now or (a in now and was(g))
            case _:
                raise Unsupported(f"{ast.to_text(g)} inside a past operator")
        if value:
            now.add(g)
    return frozenset(now)


def progress(f: ast.Formula, letter: Letter, pv: PastValues) -> Clauses:
    """What the rest of the trace must meet for `f` (in normal form) to hold at this
    position, whose letter is `letter` and whose true past subformulas are `pv`."""
    match f:
        case ast.Top():
            return TRUE
        case ast.Bottom():
            return FALSE
        case ast.Atom(text=text):
            return TRUE if text in letter else FALSE
        case ast.Yesterday() | ast.Once() | ast.Historically() | ast.Since():
            return TRUE if f in pv else FALSE
        case ast.Not(a=a):  # of a literal
            return FALSE if progress(a, letter, pv) else TRUE
        case ast.And(a=a, b=b):
            return _both(progress(a, letter, pv), progress(b, letter, pv))
        case ast.Or(a=a, b=b):
            return progress(a, letter, pv) | progress(b, letter, pv)
        case ast.Next() | ast.WeakNext():
            return frozenset({frozenset({f})})
        case ast.Until(a=a, b=b):  # b | a & X(a U b)
            return progress(b, letter, pv) | _both(progress(a, letter, pv),
                                                   frozenset({frozenset({ast.Next(f)})}))
        case ast.Release(a=a, b=b):  # b & (a | WX(a R b))
            return _both(progress(b, letter, pv),
                         progress(a, letter, pv) | frozenset({frozenset({ast.WeakNext(f)})}))
    raise TypeError(f"not in negation normal form: {f!r}")


def _both(x: Clauses, y: Clauses) -> Clauses:
    """Conjunction: a clause of each."""
    return frozenset(a | b for a in x for b in y)
