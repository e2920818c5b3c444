"""LTLf (with past) -> DFA by symbolic progression.

A state is the *residual* of the formula after the prefix read so far, kept canonical as BDDs:

* `S(last, c)`: a Boolean function over closure variables `c_psi` ("psi holds from the next
  position on") and the flag `last` ("the position just read was the last one"). The residual
  language is {eps if S[last=1]} + {w non-empty : S[last=0] with c_psi := [w |= psi]}, so
  `S[last=1]` is the acceptance bit and `S[last=0]` the obligation on the rest of the trace.
* `T_P(c)` for each past subformula `P`: the value, at the previous position, of the quantity
  P's recurrence needs (`psi` for `Y psi`, P itself for `O`, `H`, `S`). For pure-past P this is
  a constant; when P contains future operators it is itself a residual over `c`, which is what
  lets past and future nest arbitrarily.

Reading a letter applies the one-step unfolding `E_psi(atoms, last, c')` of every closure
formula (e.g. `E(a U b) = E(b) | (E(a) & !last & c'_{a U b})`) to `S[last=0]` by one vector
composition; past values enter through `E(O psi) = E(psi) | T_{O psi}[c := E]`. The atom
variables lie above `last` and the closure variables, so the distinct successors of a state are
exactly the distinct sub-BDDs hanging below the atom levels, and the paths to them are the
guards: one traversal yields the state's letter diagram (`letters.DDTable`) directly.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from macoplanner.compiler.ltlf import bdd_backend, letters
from macoplanner.compiler.ltlf.bdd_backend import Function
from macoplanner.ir_schema import ltlf as ast
from macoplanner.ir_schema.ltlf import Formula

_CLOSURE_SELF = (ast.Eventually, ast.Always, ast.Until, ast.Release, ast.WeakUntil)
_NEXTS = (ast.Next, ast.WeakNext)


@dataclass
class RawAutomaton:
    """Complete DFA, state 0 initial, not yet minimal; `accepting[0]` means nothing (eps)."""

    table: letters.DDTable
    roots: list[int]
    accepting: list[bool]
    atoms: list[str]


class _Translation:
    def __init__(self, f: Formula) -> None:
        self.f = f
        subs = list(ast.subformulas(f))
        self.subs = subs
        self.atom_texts = letters.ordered(
            g.text for g in subs if isinstance(g, ast.Atom))
        closure: dict[Formula, int] = {}

        def need(g: Formula) -> None:
            if g not in closure:
                closure[g] = len(closure)

        for g in subs:
            if isinstance(g, _NEXTS):
                need(g.a)
            elif isinstance(g, _CLOSURE_SELF):
                need(g)
        need(f)
        self.closure = closure
        ws = bdd_backend.workspace(len(self.atom_texts), len(closure))
        self.ws = ws
        b = ws.bdd
        self.bdd = b
        self.cname = {g: f"c{i}" for g, i in closure.items()}
        self.cvar = {g: b.var(n) for g, n in self.cname.items()}
        self.avar = {t: b.var(f"a{i}") for i, t in enumerate(self.atom_texts)}
        self.slot_text = {f"a{i}": t for i, t in enumerate(self.atom_texts)}
        self.past = [g for g in subs if isinstance(g, ast.PAST_TYPES)]
        self.past_index = {g: i for i, g in enumerate(self.past)}
        # Subformulas whose unfolding does not depend on past values can be unfolded once.
        dependent: set[Formula] = set()
        for g in subs:
            if isinstance(g, ast.PAST_TYPES) or (
                    not isinstance(g, _NEXTS) and any(c in dependent for c in g.children)):
                dependent.add(g)
        self.dependent = dependent
        self.static_e: dict[Formula, Function] = {}
        self._unfold(self.static_e, None)
        self.e_cache: dict[tuple[Function, ...], dict[str, Function]] = {}

    # -------------------------------------------------------------- one-step unfolding

    def _unfold(self, e: dict[Formula, Function], past: tuple[Function, ...] | None) -> None:
        """Fill `e[g]` = value of g at the current position (atoms, last, next-closure vars).

        With `past is None` only past-independent subformulas are unfolded."""
        ws, b = self.ws, self.bdd
        last = ws.last
        for g in self.subs:
            if g in e:
                continue
            if past is None and g in self.dependent:
                continue
            match g:
                case ast.Top():
                    v = ws.true
                case ast.Bottom():
                    v = ws.false
                case ast.Atom():
                    v = self.avar[g.text]
                case ast.Not():
                    v = ~e[g.a]
                case ast.And():
                    v = e[g.a] & e[g.b]
                case ast.Or():
                    v = e[g.a] | e[g.b]
                case ast.Implies():
                    v = ~e[g.a] | e[g.b]
                case ast.Iff():
                    v = b.apply("equiv", e[g.a], e[g.b])
                case ast.Next():
                    v = ~last & self.cvar[g.a]
                case ast.WeakNext():
                    v = last | self.cvar[g.a]
                case ast.Eventually():
                    v = e[g.a] | (~last & self.cvar[g])
                case ast.Always():
                    v = e[g.a] & (last | self.cvar[g])
                case ast.Until():
                    v = e[g.b] | (e[g.a] & ~last & self.cvar[g])
                case ast.Release():
                    v = e[g.b] & (e[g.a] | last | self.cvar[g])
                case ast.WeakUntil():
                    v = e[g.b] | (e[g.a] & (last | self.cvar[g]))
                case _:
                    assert past is not None
                    prev = self._compose(past[self.past_index[g]], e)
                    match g:
                        case ast.Yesterday():
                            v = prev
                        case ast.Once():
                            v = e[g.a] | prev
                        case ast.Historically():
                            v = e[g.a] & prev
                        case ast.Since():
                            v = e[g.b] | (e[g.a] & prev)
                        case _:  # pragma: no cover
                            raise TypeError(f"not an LTLf formula: {g!r}")
            e[g] = v

    def _compose(self, u: Function, e: dict[Formula, Function]) -> Function:
        """u(c) with each closure var replaced by its unfolding at the current position."""
        if u == self.ws.true or u == self.ws.false:
            return u
        sub = {self.cname[g]: e[g] for g in self.closure if self.cname[g] in u.support}
        return self.bdd.let(sub, u) if sub else u

    def unfolding(self, past: tuple[Function, ...]) -> dict[str, Function]:
        """Substitution closure-var name -> unfolding, for a given past-value vector."""
        sub = self.e_cache.get(past)
        if sub is None:
            e = dict(self.static_e)
            if self.past:
                self._unfold(e, past)
            sub = {self.cname[g]: e[g] for g in self.closure}
            if self.past:
                # next past values, as functions of (atoms, c'), for the position being read
                nxt = []
                for p in self.past:
                    carrier = p.a if isinstance(p, ast.Yesterday) else p
                    nxt.append(self.bdd.let({"last": False}, e[carrier]))
                self.e_cache[past] = sub
                self.next_past[past] = tuple(nxt)
            else:
                self.e_cache[past] = sub
        return sub

    # -------------------------------------------------------------- exploration

    def initial_past(self) -> tuple[Function, ...]:
        ws = self.ws
        return tuple(ws.true if isinstance(p, ast.Historically) else ws.false
                     for p in self.past)

    def run(self) -> RawAutomaton:
        ws, b = self.ws, self.bdd
        self.next_past: dict[tuple[Function, ...], tuple[Function, ...]] = {}
        self.table = letters.DDTable()
        init = (~ws.last & self.cvar[self.f],) + self.initial_past()
        self.ids: dict[tuple[Function, ...], int] = {init: 0}
        self.keys: list[tuple[Function, ...]] = [init]
        self.memo: dict[tuple[Function, ...], int] = {}
        roots: list[int] = []
        accepting: list[bool] = []
        keys = self.keys
        i = 0
        while i < len(keys):
            key = keys[i]
            s_fun, past = key[0], key[1:]
            accepting.append(b.let({"last": True}, s_fun) == ws.true)
            sub = self.unfolding(past)
            now = b.let({"last": False}, s_fun)
            nxt = b.let(sub, now) if now != ws.true and now != ws.false else now
            funcs = (nxt, *self.next_past[past]) if self.past else (nxt,)
            roots.append(self._cut(funcs))
            i += 1
        return RawAutomaton(self.table, roots, accepting, self.atom_texts)

    def _cut(self, funcs: tuple[Function, ...]) -> int:
        """Letter diagram of a successor tuple: branch on atom levels until every BDD's top
        variable is `last` or a closure variable; those tuples are the successor states."""
        memo = self.memo
        r = memo.get(funcs)
        if r is not None:
            return r
        lvl = min(u.level for u in funcs)
        if lvl >= self.ws.last_level:
            s = self.ids.get(funcs)
            if s is None:
                s = self.ids[funcs] = len(self.keys)
                self.keys.append(funcs)
            r = ~s
        else:
            var = None
            lo: list[Function] = []
            hi: list[Function] = []
            for u in funcs:
                if u.level == lvl:
                    var = u.var
                    u0, u1 = bdd_backend.cofactors(u)
                    lo.append(u0)
                    hi.append(u1)
                else:
                    lo.append(u)
                    hi.append(u)
            r = self.table.mk(self.slot_text[var], self._cut(tuple(lo)), self._cut(tuple(hi)))
        memo[funcs] = r
        return r


_LOCK = threading.Lock()


def translate(f: Formula) -> RawAutomaton:
    """The (unminimized) DFA of `f` over non-empty traces.

    Serialised by a lock: translations share one BDD workspace (see `bdd_backend`)."""
    with _LOCK, bdd_backend.gc_paused():
        t = _Translation(f)
        try:
            return t.run()
        finally:
            t.__dict__.clear()  # release every BDD now, while collection is paused
