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

The closure variables are not independent: in `p0 U (p1 U p2)`, `c_{p1 U p2}` implies
`c_{p0 U (p1 U p2)}`. Treated as free, they make `S` distinguish obligations no trace can tell
apart (`c_0 | c_1` and `c_0` here), which gives chains of n untils 2^n residuals and BDDs of
that size below the atoms. So every BDD is confined to the *care set* `K = last | R(c)`, where
`R` holds of each closure vector that one unfolding step can produce (`_care`): equal residual
languages then mostly get equal BDDs, the raw automaton stays close to the minimal one, and
the BDDs stay small. Confining is sound because the vector of a real trace always lies in `K`;
minimization still makes the result exact.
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
#: Past this many BDD nodes the care set is given up (K = true): it only speeds things up.
_CARE_NODES = 1 << 15


@dataclass
class RawAutomaton:
    """Complete DFA, state 0 initial, not yet minimal; `accepting[0]` means nothing (eps)."""

    table: letters.DDTable
    roots: list[int]
    accepting: list[bool]
    atoms: list[str]


@dataclass
class _Vars:
    """Where one unfolding is built: the BDDs standing for the atoms, `last` and the
    next-position closure values, and the care set every result is confined to."""

    avar: dict[str, Function]
    cvar: dict[Formula, Function]
    last: Function
    care: Function


def _preorder(f: Formula) -> list[Formula]:
    """Distinct subformulas, parents before children, left to right: a variable order that
    puts each operator next to its operands (post-order would put all atoms first)."""
    seen: set[Formula] = set()
    out: list[Formula] = []
    stack = [f]
    while stack:
        g = stack.pop()
        if g not in seen:
            seen.add(g)
            out.append(g)
            stack.extend(reversed(g.children))
    return out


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
        self.care = self._care()
        self.care_next = b.let({"last": False}, self.care)  # R: where past values live
        self.here = _Vars(self.avar, self.cvar, ws.last, self.care)
        self.static_e: dict[Formula, Function] = {}
        self._unfold(self.static_e, None, self.here)
        self.e_cache: dict[tuple[Function, ...], dict[str, Function]] = {}
        self.c_memo: dict[tuple[Function, ...], dict[Function, Function]] = {}

    # -------------------------------------------------------------- care set

    def _care(self) -> Function:
        """`K = last | R(c)`, R = the closure vectors d with d_psi = E_psi(a, last, c') for
        some letter a, flag and next vector c' (psi ranging over past-independent closure
        formulas, whose unfolding needs no past values).

        The vector of every real position satisfies these equations, so R contains it: a
        sound over-approximation of the reachable vectors, one step deep. It is computed on
        scratch variables in formula order (operands next to operators, where these BDDs are
        small), quantified, and renamed onto the closure variables."""
        ws, b = self.ws, self.bdd
        if sum(1 for g in self.closure if g not in self.dependent) < 2:
            return ws.true  # one free closure value: nothing to relate it to
        slots: dict[object, str] = {}
        for g in _preorder(self.f):
            if isinstance(g, ast.Atom):
                slots.setdefault(g.text, f"z{len(slots)}")
            if g in self.closure:
                slots[("next", g)] = f"z{len(slots)}"
                if g not in self.dependent:
                    slots[("now", g)] = f"z{len(slots)}"
        ws.ensure_scratch(len(slots))
        scratch = _Vars({t: b.var(slots[t]) for t in self.atom_texts},
                        {g: b.var(slots[("next", g)]) for g in self.closure},
                        ws.last, ws.true)
        e: dict[Formula, Function] = {}
        self._unfold(e, None, scratch)
        rel = ws.true
        for g in self.closure:
            if g not in self.dependent:
                rel &= b.apply("equiv", b.var(slots[("now", g)]), e[g])
                if len(rel) > _CARE_NODES:
                    return ws.true
        e.clear()
        gone = [n for k, n in slots.items() if not (isinstance(k, tuple) and k[0] == "now")]
        r = b.exist([*gone, "last"], rel)
        if len(r) > _CARE_NODES:
            return ws.true
        rename = {slots[("now", g)]: self.cname[g] for g in self.closure
                  if g not in self.dependent}
        return ws.last | (b.let(rename, r) if rename else r)

    # -------------------------------------------------------------- one-step unfolding

    def _unfold(self, e: dict[Formula, Function], past: tuple[Function, ...] | None,
                at: _Vars) -> None:
        """Fill `e[g]` = value of g at the current position (atoms, last, next-closure vars),
        confined to `at.care`. With `past is None` only past-independent subformulas are
        unfolded."""
        b, last, care = self.bdd, at.last, at.care
        for g in self.subs:
            if g in e:
                continue
            if past is None and g in self.dependent:
                continue
            match g:
                case ast.Top():
                    v = care
                case ast.Bottom():
                    v = b.false
                case ast.Atom():
                    v = at.avar[g.text]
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
                    v = ~last & at.cvar[g.a]
                case ast.WeakNext():
                    v = last | at.cvar[g.a]
                case ast.Eventually():
                    v = e[g.a] | (~last & at.cvar[g])
                case ast.Always():
                    v = e[g.a] & (last | at.cvar[g])
                case ast.Until():
                    v = e[g.b] | (e[g.a] & ~last & at.cvar[g])
                case ast.Release():
                    v = e[g.b] & (e[g.a] | last | at.cvar[g])
                case ast.WeakUntil():
                    v = e[g.b] | (e[g.a] & (last | at.cvar[g]))
                case _:
                    assert past is not None
                    sub = {self.cname[h]: e[h] for h in self.closure if h in e}
                    prev = self._compose(past[self.past_index[g]], sub, {})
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
            e[g] = v & care

    def _compose(self, u: Function, sub: dict[str, Function],
                 memo: dict[Function, Function]) -> Function:
        """`u[c := sub] & K` for `u` over closure vars, by Shannon expansion over u's nodes
        (`ite` with confined operands stays confined, so no intermediate BDD leaves the care
        set, unlike a plain vector composition). Every unfolded vector lies in R, so `u` is
        first simplified where R is false, which leaves the result as it is. `memo` may be
        shared between calls with the same `sub`."""
        b = self.bdd
        u = bdd_backend.restrict(u, self.care_next)
        if not memo:
            memo[b.true] = self.care
            memo[b.false] = b.false
        stack = [u]
        while stack:
            x = stack[-1]
            if x in memo:
                stack.pop()
                continue
            lo, hi = bdd_backend.cofactors(x)
            if lo not in memo or hi not in memo:
                stack.extend(y for y in (lo, hi) if y not in memo)
                continue
            stack.pop()
            name = x.var
            g = sub.get(name)
            memo[x] = b.ite(b.var(name) if g is None else g, memo[hi], memo[lo])
        return memo[u]

    def unfolding(self, past: tuple[Function, ...]) -> dict[str, Function]:
        """Substitution closure-var name -> unfolding, for a given past-value vector."""
        sub = self.e_cache.get(past)
        if sub is None:
            e = dict(self.static_e)
            if self.past:
                self._unfold(e, past, self.here)
            sub = {self.cname[g]: e[g] for g in self.closure}
            if self.past:
                # next past values, as functions of (atoms, c'), for the position being read
                nxt = []
                for p in self.past:
                    carrier = p.a if isinstance(p, ast.Yesterday) else p
                    nxt.append(self.bdd.let({"last": False}, e[carrier]))
                self.next_past[past] = tuple(nxt)
            self.e_cache[past] = sub
            self.c_memo[past] = {}
        return sub

    # -------------------------------------------------------------- exploration

    def initial_past(self) -> tuple[Function, ...]:
        ws = self.ws
        return tuple(self.care_next if isinstance(p, ast.Historically) else ws.false
                     for p in self.past)

    def run(self) -> RawAutomaton:
        ws, b = self.ws, self.bdd
        self.next_past: dict[tuple[Function, ...], tuple[Function, ...]] = {}
        self.table = letters.DDTable()
        init = (~ws.last & self.cvar[self.f] & self.care,) + self.initial_past()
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
            nxt = self._compose(now, sub, self.c_memo[past])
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
