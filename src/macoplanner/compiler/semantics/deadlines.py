"""Time-bounded responses, `after a within N s b`: the step at which a plan's waits make a
response late (docs/spec-language.md, "Rule templates").

Time passes only in `wait` steps. Position i of the trace is the letter of (x_i, u_{i+1}); the
wait of u_{i+1} lies between position i and i + 1. Every position with `a` needs a position
j >= i with `b` such that the waits of steps i + 1 .. j add up to at most N s. The oldest
unanswered trigger has the tightest deadline and one `b` answers every trigger before it, so
one clock suffices: it starts at a trigger while none is pending, stops at `b`, and the rule
is late at the first step whose wait carries it past N s. Whether `b` comes at all before the
plan ends is the untimed part G(a -> F b), checked by the rule's automaton like `eventually`:
a plan that ends with a trigger unanswered is rejected even before N s have passed, because it
hands the device over in the state the rule forbids to leave.

With unknown values (three-valued) a trigger that may hold starts the clock and a response
that may not hold does not stop it (fail-closed).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from macoplanner.compiler.semantics.conditions import and3, not3, or3

if TYPE_CHECKING:
    from macoplanner.ir_schema import ltlf as L

#: The truth of an atom (by text) at the position being read: True, False or None (unknown).
AtomValue = Callable[[str], bool | None]
#: A propositional template argument as plain data, so the compiled model pickles without the
#: IR: True, False, ("atom", text), ("not", p) or (op, p, q) with op in and, or, implies, iff.
Prop = bool | tuple


@dataclass(frozen=True)
class Deadline:
    """A compiled `after a within N s b`: a and b as plain data and as written, the bound, and
    the global atom index of every atom text they read."""

    trigger: Prop
    response: Prop
    bound_s: float
    read: dict[str, int]
    trigger_text: str
    response_text: str


def plain(f: L.Formula) -> Prop:
    """The plain-data form of a propositional formula (compile time)."""
    from macoplanner.ir_schema import ltlf as L

    if isinstance(f, L.Top | L.Bottom):
        return isinstance(f, L.Top)
    if isinstance(f, L.Atom):
        return ("atom", f.text)
    if isinstance(f, L.Not):
        return ("not", plain(f.a))
    for op, cls in (("and", L.And), ("or", L.Or), ("implies", L.Implies), ("iff", L.Iff)):
        if isinstance(f, cls):
            return (op, plain(f.a), plain(f.b))  # type: ignore[attr-defined]
    raise ValueError(f"not a propositional template argument: {L.to_text(f)}")


def value(p: Prop, atom: AtomValue) -> bool | None:
    """Kleene value of a propositional formula (a template argument) at one position, in the
    connectives of `conditions`."""
    if isinstance(p, bool):
        return p
    if p[0] == "atom":
        return atom(p[1])
    if p[0] == "not":
        return not3(value(p[1], atom))
    a, b = value(p[1], atom), value(p[2], atom)
    if p[0] == "iff":
        return None if a is None or b is None else a == b
    if p[0] == "implies":
        return or3(not3(a), b)
    return and3(a, b) if p[0] == "and" else or3(a, b)


def late(trigger: Prop, response: Prop, bound_s: float,
         atoms_at: Sequence[AtomValue], waits: Sequence[float]) -> tuple[int, bool] | None:
    """(position, certain) of the first step that makes a response late, or None.

    `atoms_at[i]` reads position i; `waits[i]` is the seconds of the step taken after it (0
    for other primitives and for a step not taken). `certain` is False when an unknown value
    started or failed to stop the clock."""
    pending = False
    certain = True
    clock = 0.0
    for i, atom in enumerate(atoms_at):
        a = value(trigger, atom) if not pending else True
        if a is False:
            continue
        b = value(response, atom)
        if b is True:
            pending, certain, clock = False, True, 0.0
            continue
        if not pending:
            pending, certain, clock = True, a is True, 0.0
        certain = certain and b is False
        clock += waits[i] if i < len(waits) else 0.0
        if clock > bound_s:
            return i, certain
    return None
