"""DFA exports: Graphviz DOT, JSON and HOA v1.

Guards are printed as irredundant sums of products (Minato–Morreale ISOP on the guard BDD),
in LTLf syntax, so a label such as `press(OFF_BUTTON) & !load == OFF` re-parses as a formula
(a comparison is an atom, so `!load == OFF` is `!(load == OFF)`).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from typing import Any

from macoplanner.compiler.ltlf import bdd_backend
from macoplanner.compiler.ltlf.bdd_backend import Function
from macoplanner.compiler.ltlf.dfa import DFA
from macoplanner.ir_schema import ltlf as ast

Cube = tuple[tuple[str, bool], ...]


def isop(u: Function, order: Sequence[str] = ()) -> list[Cube]:
    """An irredundant sum-of-products cover of `u` (a guard-manager BDD), cubes as
    ((atom, polarity), ...).

    The recursion splits on atoms in `order` (then by text), not in the manager's variable
    order: that order is the process's first-seen order of atoms, so it would make the text
    depend on what else was translated before. The cover is a function of `u` and `order`."""
    pos = {t: i for i, t in enumerate(order)}
    with bdd_backend.gc_paused():
        memo: dict[tuple[Function, Function], tuple[list[Cube], Function]] = {}
        try:
            return _isop(bdd_backend.guard_manager(), u, u,
                         lambda t: (pos.get(t, len(pos)), t), memo)[0]
        finally:
            memo.clear()


def _isop(b: Any, lower: Function, upper: Function, key: Callable[[str], tuple[int, str]],
          memo: dict[tuple[Function, Function], tuple[list[Cube], Function]]
          ) -> tuple[list[Cube], Function]:
    """Minato–Morreale: a cover c with lower <= c <= upper, and the function it denotes."""
    if lower == b.false:
        return [], b.false
    if upper == b.true:
        return [()], b.true
    got = memo.get((lower, upper))
    if got is not None:
        return got
    var = min(b.support(lower) | b.support(upper), key=key)
    x = b.var(var)
    l0, l1 = b.let({var: False}, lower), b.let({var: True}, lower)
    u0, u1 = b.let({var: False}, upper), b.let({var: True}, upper)
    c0, f0 = _isop(b, l0 & ~u1, u0, key, memo)
    c1, f1 = _isop(b, l1 & ~u0, u1, key, memo)
    rest = (l0 & ~f0) | (l1 & ~f1)
    cs, fs = _isop(b, rest, u0 & u1, key, memo)
    cover = ([((var, False), *c) for c in c0] + [((var, True), *c) for c in c1] + cs)
    result = (cover, (~x & f0) | (x & f1) | fs)
    memo[(lower, upper)] = result
    return result


def cover_formula(cover: list[Cube]) -> ast.Formula:
    """The cover as an LTLf propositional formula (`true`/`false` for the trivial cases)."""
    if not cover:
        return ast.Bottom()
    terms: list[ast.Formula] = []
    for cube in cover:
        lits: list[ast.Formula] = [ast.Atom(v) if pos else ast.Not(ast.Atom(v)) for v, pos in cube]
        if not lits:
            return ast.Top()
        term = lits[0]
        for lit in lits[1:]:
            term = ast.And(term, lit)
        terms.append(term)
    out = terms[0]
    for t in terms[1:]:
        out = ast.Or(out, t)
    return out


def guard_text(u: Function, order: Sequence[str] = ()) -> str:
    """A readable, re-parseable Boolean expression for a guard BDD; atoms appear in `order`
    (then by text), the same whatever the process translated before."""
    return ast.to_text(cover_formula(isop(u, order)))


def atom_order(dfa: DFA) -> list[str]:
    """The DFA's atoms as its formula first mentions them (the rest by text): the order its
    guards and HOA `AP:` line use."""
    seen = [g.text for g in ast.subformulas(dfa.formula) if isinstance(g, ast.Atom)
            ] if dfa.formula is not None else []
    first = [t for t in dict.fromkeys(seen) if t in dfa.atoms]
    return first + sorted(dfa.atoms.difference(first))


def _transitions(dfa: DFA) -> list[tuple[int, int, Function]]:
    out = []
    for s in range(dfa.num_states):
        for t, g in sorted(dfa.guards(s).items()):
            out.append((s, t, g))
    return out


# ------------------------------------------------------------------ DOT


def _dot_quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def to_dot(dfa: DFA, name: str = "DFA") -> str:
    """Graphviz text: double circles accept, the dead state (if any) is dashed and grey, one
    edge per (source, target) labelled with its guard."""
    lines = [f"digraph {_dot_quote(name)} {{", "  rankdir=LR;",
             '  node [shape=circle, fontname="Helvetica"];',
             '  edge [fontname="Courier"];',
             '  __start [shape=point, label=""];',
             f"  __start -> {dfa.initial};"]
    if dfa.formula is not None:
        lines.insert(2, f"  label={_dot_quote(ast.to_text(dfa.formula))}; labelloc=t;")
    for s in range(dfa.num_states):
        attrs = ["shape=doublecircle"] if s in dfa.accepting else []
        if dfa.is_dead(s):
            attrs += ["style=dashed", "color=grey50", "fontcolor=grey50"]
        if attrs:
            lines.append(f"  {s} [{', '.join(attrs)}];")
    order = atom_order(dfa)
    for s, t, g in _transitions(dfa):
        lines.append(f"  {s} -> {t} [label={_dot_quote(guard_text(g, order))}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ JSON


def to_dict(dfa: DFA) -> dict[str, Any]:
    """Plain data: states are 0..num_states-1; `dead` lists states that cannot reach
    acceptance; each transition carries its guard as text."""
    order = atom_order(dfa)
    return {
        "formula": ast.to_text(dfa.formula) if dfa.formula is not None else None,
        "atoms": sorted(dfa.atoms),
        "states": dfa.num_states,
        "initial": dfa.initial,
        "accepting": sorted(dfa.accepting),
        "dead": [s for s in range(dfa.num_states) if dfa.is_dead(s)],
        "transitions": [{"from": s, "to": t, "guard": guard_text(g, order)}
                        for s, t, g in _transitions(dfa)],
    }


def to_json(dfa: DFA, indent: int | None = 2) -> str:
    return json.dumps(to_dict(dfa), indent=indent)


# ------------------------------------------------------------------ HOA


def _hoa_quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_hoa(dfa: DFA, name: str | None = None) -> str:
    """HOA v1 in the convention Spot uses for finite-word automata.

    `Acceptance: 1 Inf(0)` with state-based marks: a finite word is accepted iff the run ends
    in a state marked `{0}` (Spot's `autfilt --to-finite` / LTLf outputs read the same way).
    `AP:` lists the atom texts in `atom_order`; edge labels use their indices.
    Traces are non-empty, so the mark on the initial state does not speak about the empty
    word (minimization may merge the initial state with an accepting one).
    """
    aps = atom_order(dfa)
    index = {a: i for i, a in enumerate(aps)}
    title = name if name is not None else (
        ast.to_text(dfa.formula) if dfa.formula is not None else "DFA")
    out = ["HOA: v1", f"name: {_hoa_quote(title)}", f"States: {dfa.num_states}",
           f"Start: {dfa.initial}",
           "AP: " + " ".join([str(len(aps)), *(_hoa_quote(a) for a in aps)]),
           "acc-name: Buchi", "Acceptance: 1 Inf(0)",
           "properties: trans-labels explicit-labels state-acc deterministic complete",
           "--BODY--"]
    for s in range(dfa.num_states):
        out.append(f"State: {s}" + (" {0}" if s in dfa.accepting else ""))
        for t, g in sorted(dfa.guards(s).items()):
            out.append(f"[{_hoa_label(isop(g, aps), index)}] {t}")
    out.append("--END--")
    return "\n".join(out) + "\n"


def _hoa_label(cover: list[Cube], index: dict[str, int]) -> str:
    if not cover:
        return "f"
    terms = []
    for cube in cover:
        if not cube:
            return "t"
        terms.append("&".join(("" if pos else "!") + str(index[v]) for v, pos in cube))
    return " | ".join(terms)
