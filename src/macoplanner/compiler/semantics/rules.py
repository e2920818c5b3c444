"""The rule tables of the compiled model: LTLf rules as integer DFAs over numbered atoms.

Each rule's formula comes typed from the IR: its atoms are conditions, lowered like every
other condition, and action patterns, interned in the pattern table. The DFA is built by
`compiler.ltlf` and, for rules with few atoms, explored into a transition table at compile
time; larger rules keep their formula and are tabulated lazily at check time (`linked.py`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.deadlines import Deadline, plain
from macoplanner.compiler.semantics.patterns import PatternTable
from macoplanner.compiler.semantics.symtab import Source

if TYPE_CHECKING:  # the warm check path unpickles rule tables without the IR
    from macoplanner.ir_schema import expr as X
    from macoplanner.ir_schema import ltlf as L
    from macoplanner.ir_schema import model as M

#: Rules with more atoms than this are tabulated lazily at check time instead of compile time.
MAX_TABULATED_ATOMS = 10


@dataclass(frozen=True)
class AtomC:
    """An atom of the LTLf rules: a state proposition or an action event."""

    text: str
    kind: str  # "state" | "action"
    cond: int  # state: lowered condition; action: pattern index
    deps: frozenset[int]


@dataclass
class RuleC:
    name: str
    template: str
    formula: str  # canonical text, for reports
    atoms: tuple[int, ...]  # global atom indices, in the DFA's letter-bit order
    initial: int = 0
    table: list[list[int]] | None = None  # table[state][local letter] → state
    accepting: frozenset[int] = frozenset()
    dead: frozenset[int] = frozenset()
    deps: frozenset[int] = frozenset()
    source: Source | None = None
    tree: L.Formula | None = None  # only where `table` is None: the DFA is built at check time
    #: `within` rules only: read by `deadlines.late`
    deadline: Deadline | None = None


class Lowering(Protocol):
    """What rule lowering needs of the device compiler."""

    patterns: PatternTable

    def cond(self, lowered: C.LCond) -> int: ...

    def error(self, code: str, message: str, span: Any, help: str | None = None) -> None: ...


def lower_rules(comp: Lowering, rules: Sequence[M.Rule], low: C.Lowerer,
                source: Callable[[M.Rule], Source | None]) -> tuple[list[AtomC], list[RuleC]]:
    """Every rule with its DFA; atoms shared across rules by canonical text."""
    from macoplanner.compiler import ltlf
    from macoplanner.ir_schema import ltlf as L

    atoms: list[AtomC] = []
    atom_index: dict[str, int] = {}
    out: list[RuleC] = []
    for r in rules:
        try:
            dfa = ltlf.compile_dfa(r.formula)
        except Exception as e:  # the engine's own errors (size limits) are spec errors
            comp.error("E004", f"rule {r.name}: cannot build its automaton: {e}", r.span)
            continue
        typed = L.atom_exprs(r.formula)
        local = sorted(dfa.atoms)

        def intern(text: str, r: M.Rule = r, typed: dict[str, Any] = typed) -> int | None:
            if text not in atom_index:
                atom = _atom(comp, low, r, text, typed.get(text))
                if atom is None:
                    return None
                atom_index[text] = len(atoms)
                atoms.append(atom)
            return atom_index[text]

        idxs = [intern(text) for text in local]
        deadline = _deadline(comp, low, r) if r.within is not None else None
        # the clock reads every atom of a and b, also those the automaton simplified away
        clock = {t: intern(t) for t in typed} if deadline is not None else {}
        if None in idxs or None in clock.values() or (r.within is not None and not deadline):
            continue
        local_idx = tuple(i for i in idxs if i is not None)
        read = {t: i for t, i in clock.items() if i is not None}
        rule = RuleC(r.name, r.template, L.to_text(r.formula), local_idx,
                     deps=frozenset().union(*(atoms[i].deps for i in (*local_idx, *read.values()))),
                     source=source(r))
        if deadline is not None:
            trig, resp, bound = deadline
            rule.deadline = Deadline(plain(trig), plain(resp), bound, read, str(trig), str(resp))
        if len(local) <= MAX_TABULATED_ATOMS:
            tabulate(rule, dfa, local)
        else:
            rule.tree = r.formula
        out.append(rule)
    return atoms, out


def _deadline(comp: Lowering, low: C.Lowerer,
              r: M.Rule) -> tuple[L.Formula, L.Formula, float] | None:
    """A `within` rule's trigger, response and bound in seconds; None after a diagnostic."""
    from macoplanner.ir_schema import ltlf as L

    q = r.within
    assert q is not None
    try:
        seconds = low.units.convert(q.value, q.unit, "s")
    except Exception:  # pint's errors: not a unit of time
        comp.error("E004", f"rule {r.name}: 'within {q.value:g} {q.unit}' is not a duration",
                   q.span or r.span, "write the bound in s, min or h")
        return None
    if seconds < 0:
        comp.error("E004", f"rule {r.name}: a time bound cannot be negative", q.span or r.span)
        return None
    trigger, response = (L.from_condition(a) for a in r.args)
    return trigger, response, seconds


def _atom(comp: Lowering, low: C.Lowerer, r: M.Rule, text: str,
          e: X.Expr | None) -> AtomC | None:
    """One atom, lowered; None (after a diagnostic) when it cannot be."""
    from macoplanner.ir_schema import expr as X

    if e is None:  # fail closed: an atom the parser did not type
        comp.error("E004", f"rule {r.name}: atom '{text}' is not a condition", r.span)
        return None
    if isinstance(e, X.Pattern):
        return AtomC(text, "action", comp.patterns.index(e), frozenset())
    try:
        lowered = low.lower(e)
    except C.LowerError as err:
        comp.error(err.code, f"rule {r.name}: {err.message}", r.span, err.help)
        return None
    return AtomC(text, "state", comp.cond(lowered), C.deps(lowered))


def tabulate(rule: RuleC, dfa: Any, local: list[str]) -> None:
    """Explore the DFA from its initial state over every letter of its atoms and store the
    reachable part as an integer table, with accepting and dead states."""
    ids: dict[Any, int] = {dfa.initial: 0}
    order = [dfa.initial]
    table: list[list[int]] = []
    n = len(local)
    letters = [frozenset(local[b] for b in range(n) if (m >> b) & 1) for m in range(1 << n)]
    i = 0
    while i < len(order):
        q = order[i]
        row = []
        for letter in letters:
            nq = dfa.step(q, letter)
            j = ids.get(nq)
            if j is None:
                j = ids[nq] = len(order)
                order.append(nq)
            row.append(j)
        table.append(row)
        i += 1
    rule.initial = 0
    rule.table = table
    rule.accepting = frozenset(ids[q] for q in order if q in dfa.accepting)
    rule.dead = frozenset(ids[q] for q in order if dfa.is_dead(q))
