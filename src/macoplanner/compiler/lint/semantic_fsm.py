"""E064: two transitions out of one mode, triggered by one action, with overlapping guards.

The action model is deterministic, so for one action in one state the FSM table should name
one target: two transitions m -> m1 and m -> m2 (m1 != m2) whose triggers some action of the
device matches both, and whose guards hold together in a state of mode m, make the table
nondeterministic. z3 decides `mode(m) & guard1 & guard2` over the typed state variables, with
the action patterns inside the guards fixed by that action.

Automatic transitions are not compared: `auto` is not one event but every change the device
makes by itself (an engine firing, a trip, a timer running out), and which one happens is
decided by the action model's own `auto` rules, in spec order. Two `auto` edges out of one
mode (STARTING -> RUNNING and STARTING -> FAULTED) describe two different events, so their
guards may well hold together.
"""

from __future__ import annotations

import itertools
from typing import Any

from macoplanner.compiler.lint.semantic_context import DeviceContext
from macoplanner.compiler.lint.semantic_letters import vocabulary
from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.patterns import match_bits
from macoplanner.compiler.semantics.values import value_text


def check_fsm_guards(ctx: DeviceContext) -> None:
    cd = ctx.cd
    if not cd.fsms:
        return
    acts = [(a, match_bits(cd.patterns, a, cd.symbols, cd.units)) for a in vocabulary(cd)]
    for f_ir in ctx.device.fsms:
        fc = next((f for f in cd.fsms if f.name == f_ir.name), None)
        if fc is None or len(fc.transitions) != len(f_ir.transitions):
            continue  # names that are not modes: the static checks report them
        pairs = list(zip(f_ir.transitions, fc.transitions, strict=True))
        for m, mode in enumerate(fc.modes):
            out = [p for p in pairs if m in p[1].sources and p[1].trigger is not None]
            for (ta, a), (tb, b) in itertools.combinations(out, 2):
                if a.target == b.target:
                    continue
                found = _overlap(ctx, fc.mode_conds[m], a, b, acts)
                if found is None:
                    continue
                action, state = found
                ctx.lint.report(
                    "E064", ctx.lint.anchor(tb),
                    f"fsm {fc.name}: in mode {mode}, {action} may lead to {fc.modes[a.target]} "
                    f"or to {fc.modes[b.target]}: the guards of both transitions hold at once",
                    f"both hold when {state}" if state else "both guards always hold",
                    [f"the other transition is at {ctx.where_text(ta)}: {a.text}"])


def _overlap(ctx: DeviceContext, mode_cond: int, a: Any, b: Any,
             acts: list[tuple[Any, int]]) -> tuple[str, str] | None:
    """(action text, witness state) for the first action of the vocabulary matching both
    triggers under which both guards can hold in the mode."""
    cd = ctx.cd
    space = ctx.space
    tried: set[int] = set()
    for action, bits in acts:
        if not ((bits >> a.trigger) & 1 and (bits >> b.trigger) & 1) or bits in tried:
            continue
        tried.add(bits)
        pats = {k: True for k in range(len(cd.patterns.keys)) if (bits >> k) & 1}
        conds = [cd.conds[mode_cond]]
        conds += [cd.conds[g] for g in (a.guard, b.guard) if g is not None]
        deps = sorted(set().union(*(C.deps(c) for c in conds)))
        sol = space.solve([space.cond(c, pats) for c in conds], deps)
        if sol is not None:
            return action.text(cd.symbols), _state_text(ctx, sol)
    return None


def _state_text(ctx: DeviceContext, sol: dict[int, Any]) -> str:
    slots = ctx.cd.symbols.slots
    return ", ".join(f"{slots[i].name} = {value_text(v, slots[i].unit)}"
                     for i, v in sorted(sol.items()))
