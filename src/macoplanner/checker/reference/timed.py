"""The reference's reading of `after a within N s b`, straight from its definition.

Every position i where `a` holds needs a position j >= i where `b` holds, with the waits of
the steps taken between them (steps i + 1 .. j) adding up to at most N s. A trigger left
unanswered is violated for good at the first position k >= i with no `b` in i .. k whose
wait carries the time since i past N s; the rule is violated at the earliest such k over all
triggers. A plan that ends first is the untimed part's concern (G(a -> F b)).
"""

from __future__ import annotations

from collections.abc import Sequence

from macoplanner.checker.reference.model import convert
from macoplanner.ir_schema import ltlf
from macoplanner.ir_schema import model as M


def bound_seconds(rule: M.Rule) -> float | None:
    q = rule.within
    return None if q is None else convert(q.value, q.unit or "s", "s")


def holds(f: ltlf.Formula, letter: frozenset[str]) -> bool:
    """A template argument (propositional) at one position."""
    if isinstance(f, ltlf.Top | ltlf.Bottom):
        return isinstance(f, ltlf.Top)
    if isinstance(f, ltlf.Atom):
        return f.text in letter
    if isinstance(f, ltlf.Not):
        return not holds(f.a, letter)
    a, b = holds(f.a, letter), holds(f.b, letter)  # type: ignore[attr-defined]
    return {ltlf.And: a and b, ltlf.Or: a or b, ltlf.Implies: (not a) or b,
            ltlf.Iff: a == b}[type(f)]


def late(rule: M.Rule, trace: Sequence[frozenset[str]], waits: Sequence[float]) -> int | None:
    """The position at which the waits make `rule` late, or None; `waits[i]` is the seconds
    waited by the step taken after position i."""
    bound = bound_seconds(rule)
    if bound is None:
        return None
    trigger, response = (ltlf.from_condition(e) for e in rule.args)
    first: int | None = None
    for i, letter in enumerate(trace):
        if not holds(trigger, letter):
            continue
        elapsed = 0.0
        for k in range(i, len(trace)):
            if holds(response, trace[k]):
                break
            elapsed += waits[k] if k < len(waits) else 0.0
            if elapsed > bound:
                first = k if first is None else min(first, k)
                break
    return first
