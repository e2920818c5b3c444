"""Which way the safety constraints read each boolean fact: the value that lets them pass.

A constraint reads a fact *permissively* at value v when v is the value that makes it allow
more: `requires f`, an FSM guard `f`, a rule's `G(a -> f)` let the step pass at f = true; a
safety trigger `when !f forbid a` lets it pass at f = true too. A default equal to a
permissive value of a fact the robot cannot observe assumes the safe case (lint W034); the
opposite value is the fact's *restrictive* value, under which reachability searches when the
task does not confirm a fact declared `= unknown`.

Read over the IR (one walk per constraint kind, polarity-tracking), so lint and the PDDL
task share one answer. Only the constraints that decide legality count: action `requires`,
safety clauses (those derived from `only when` included), FSM guards and temporal rules;
procedure steps do not (they are what issue 2 is about: facts checked only there).
"""

from __future__ import annotations

from collections.abc import Iterator

from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import ltlf as L
from macoplanner.ir_schema import model as M

#: (fact, permissive value, the constraint that reads it)
Reading = tuple[str, bool, str]


def readings(device: M.Device) -> Iterator[Reading]:
    """Every (boolean fact, permissive value, constraint) of the device's constraints."""
    w = _Walker(device)
    for a in device.actions:
        for r in a.requires:
            yield from w.expr(r.condition, True, f"action {X.pattern_text(a.pattern)}")
    for k in device.safety:
        yield from w.expr(k.trigger, False, f"safety {k.name}")
    for f in device.fsms:
        for t in f.transitions:
            if t.guard is not None:
                yield from w.expr(t.guard, True, f"fsm {f.name}")
    for rule in device.rules:
        yield from w.formula(rule.formula, True, f"rule {rule.name}")


def permissive(device: M.Device) -> dict[str, set[bool]]:
    """fact → the values at which some constraint reads it permissively."""
    out: dict[str, set[bool]] = {}
    for fact, value, _ in readings(device):
        out.setdefault(fact, set()).add(value)
    return out


def restrictive(device: M.Device) -> dict[str, bool]:
    """fact → the one value no constraint reads permissively (facts read both ways, or not at
    all, have none)."""
    return {f: not next(iter(vs)) for f, vs in permissive(device).items() if len(vs) == 1}


class _Walker:
    def __init__(self, device: M.Device) -> None:
        self.bools = {s.name for s in device.states if s.type == "bool"}
        self.bound = {c.name: c.bind for c in device.controls if c.bind in self.bools}
        self.modes = {m.name: m.predicate for m in device.modes}

    def expr(self, e: X.Expr, pos: bool, where: str, seen: frozenset[str] = frozenset()
             ) -> Iterator[Reading]:
        """`pos`: the constraint passes more easily when `e` is true."""
        if isinstance(e, X.Not):
            yield from self.expr(e.arg, not pos, where, seen)
        elif isinstance(e, X.And | X.Or):
            for a in e.args:
                yield from self.expr(a, pos, where, seen)
        elif isinstance(e, X.Implies):
            yield from self.expr(e.left, not pos, where, seen)
            yield from self.expr(e.right, pos, where, seen)
        elif isinstance(e, X.Ref):
            name = self.bound.get(e.name, e.name)
            if name in self.bools:
                yield name, pos, where
            elif name in self.modes and name not in seen:
                yield from self.expr(self.modes[name], pos, where, seen | {name})
        elif isinstance(e, X.Cmp) and e.op in ("==", "!="):
            for var, lit in ((e.left, e.right), (e.right, e.left)):
                if isinstance(var, X.Ref) and isinstance(lit, X.BoolLit):
                    name = self.bound.get(var.name, var.name)
                    if name in self.bools:
                        yield name, pos == (lit.value == (e.op == "==")), where

    def formula(self, f: L.Formula, pos: bool, where: str) -> Iterator[Reading]:
        if isinstance(f, L.Atom):
            if f.expr is not None and not isinstance(f.expr, X.Pattern):
                yield from self.expr(f.expr, pos, where)
        elif isinstance(f, L.Not):
            yield from self.formula(f.a, not pos, where)
        elif isinstance(f, L.Implies):
            yield from self.formula(f.a, not pos, where)
            yield from self.formula(f.b, pos, where)
        elif isinstance(f, L.Iff):  # both ways
            for child in f.children:
                yield from self.formula(child, pos, where)
                yield from self.formula(child, not pos, where)
        else:  # the temporal operators, And, Or: monotone in every operand
            for child in getattr(f, "children", ()):
                yield from self.formula(child, pos, where)
