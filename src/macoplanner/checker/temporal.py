"""LTLf rules over the labelled trace σ = ⟨L(x0,u1), …, L(x_{N-1},u_N), L_T(x_N)⟩.

Every rule's DFA reads the trace; a rule is violated at the earliest position after which no
continuation is accepted (its DFA enters a dead state), or — an eventuality still open when
the plan ends — at the terminal position. Positions map to steps: position i (0-based) is step
i + 1, and the terminal position N is step N. When the rollout stopped at a failing
precondition the trace is a prefix: dead states are still violations, the end-of-plan check
is not made (the plan never ends there).

With unknown values an atom may be unknown at a position: the rule is then followed under
every completion of its unknown atoms (a set of DFA states), and it is violated as soon as
some completion is, with a message naming the unknown values (fail-closed).

A `within` rule is also late at the first wait that carries its oldest unanswered trigger
past the bound (`semantics.deadlines`); it is then reported there, not as open at the end.
"""

from __future__ import annotations

from typing import Any

from macoplanner.compiler.semantics import deadlines
from macoplanner.compiler.semantics.conditions import NO_ACTION
from macoplanner.compiler.semantics.findings import (
    Finding,
    Findings,
    assignments,
    unknown_clause,
    unknown_names,
)
from macoplanner.compiler.semantics.linked import View
from macoplanner.compiler.semantics.rollout import Rollout
from macoplanner.compiler.semantics.values import UNKNOWN


def positions(view: View, r: Rollout) -> list[Any]:
    """The letters of the trace: one per rolled-out step (pre-action), plus the terminal
    letter (state atoms only) when the plan was rolled out to its end."""
    letters = list(r.labels)
    if r.stopped is None:
        letters.append(view.label(r.final, NO_ACTION))
    return letters


def check_rules(view: View, r: Rollout, out: Findings) -> None:
    if not view.linked.cd.rules:
        return
    letters = positions(view, r)
    if view.three_valued:
        _run3(view, r, letters, out)
    else:
        _run(view, r, letters, out)


def _late(view: View, r: Rollout, letters: list[Any], out: Findings) -> set[int]:
    """Report every `within` rule made late by the plan's waits; their indices."""
    cd = view.linked.cd
    found: set[int] = set()
    waits = [st.plan.action.seconds or 0.0 if st.plan.action.primitive == "wait" else 0.0
             for st in r.steps]
    for k, rule in enumerate(cd.rules):
        if rule.deadline is None:
            continue
        d = rule.deadline
        reads = [_atom_reader(d.read, letter, view.three_valued) for letter in letters]
        hit = deadlines.late(d.trigger, d.response, d.bound_s, reads, waits)
        if hit is None:
            continue
        i, certain = hit
        unknown = () if certain else tuple(sorted(
            set().union(*(_unknown_atoms(view, r, k, j, letters[j][1]) for j in range(i + 1)))))
        _report(view, r, k, i, out, "late", unknown or ())
        found.add(k)
    return found


def _atom_reader(index: dict[str, int], letter: Any, three: bool) -> deadlines.AtomValue:
    bits, ubits = letter if three else (letter, 0)

    def read(text: str) -> bool | None:
        g = index[text]
        return None if (ubits >> g) & 1 else bool((bits >> g) & 1)

    return read


def _run(view: View, r: Rollout, letters: list[int], out: Findings) -> None:
    prod = view.linked.product
    step = prod.step
    dead_masks = prod.dead
    late = _late(view, r, letters, out)
    pid = 0
    dead = 0
    for i, letter in enumerate(letters):
        pid = step(pid, letter)
        d = dead_masks[pid]
        if d != dead:
            new = d & ~dead
            dead = d
            for k in _bits(new):
                _report(view, r, k, i, out, "dead")
    if r.stopped is None:
        acc = prod.accept[pid]
        for k in range(len(prod.rules)):
            if not (acc >> k) & 1 and not (dead >> k) & 1 and k not in late:
                _report(view, r, k, len(letters) - 1, out, "open")


def _run3(view: View, r: Rollout, letters: list[tuple[int, int]], out: Findings) -> None:
    prod = view.linked.product
    late = _late(view, r, letters, out)
    for k, rt in enumerate(prod.rules):
        if k in late:  # the untimed part G(a -> F b) is never dead: late is the earliest
            continue
        states = {rt.rule.initial}
        unknown: set[str] = set()
        reported = False
        for i, (bits, ubits) in enumerate(letters):
            lb, lu = prod.local(k, bits), prod.local(k, ubits)
            if lu:
                unknown.update(_unknown_atoms(view, r, k, i, ubits))
            states = {rt.step(q, lb | sub) for q in states for sub in _submasks(lu)}
            dead = [q in rt.dead for q in states]
            if any(dead):
                _report(view, r, k, i, out, "dead", () if all(dead) else tuple(sorted(unknown)))
                reported = True
                break
        if reported or r.stopped is not None:
            continue
        acc = [q in rt.accepting for q in states]
        if not all(acc):
            _report(view, r, k, len(letters) - 1, out, "open",
                    () if not any(acc) else tuple(sorted(unknown)))


def _unknown_atoms(view: View, r: Rollout, k: int, i: int, ubits: int) -> list[str]:
    cd = view.linked.cd
    state = _state_at(r, i)
    names: list[str] = []
    rule = cd.rules[k]
    clock = rule.deadline.read.values() if rule.deadline is not None else ()
    for g in sorted({*rule.atoms, *clock}):
        if (ubits >> g) & 1:
            names.extend(unknown_names(cd.symbols, state, cd.atoms[g].deps))
    return names


def _submasks(mask: int) -> list[int]:
    out = []
    sub = mask
    while True:
        out.append(sub)
        if sub == 0:
            return out
        sub = (sub - 1) & mask


def _bits(mask: int) -> list[int]:
    out = []
    k = 0
    while mask:
        if mask & 1:
            out.append(k)
        mask >>= 1
        k += 1
    return out


def _state_at(r: Rollout, i: int) -> list[Any]:
    """x_i, the state labelled at position i."""
    return r.x0 if i == 0 else (r.steps[i - 1].after if i - 1 < len(r.steps) else r.final)


def _action_at(r: Rollout, i: int) -> Any:
    if i < len(r.steps):
        return r.steps[i].plan
    if r.stopped is not None and i == len(r.steps):
        return r.stopped_plan
    return None


def _report(view: View, r: Rollout, k: int, i: int, out: Findings, how: str,
            unknown: tuple[str, ...] = ()) -> None:
    cd = view.linked.cd
    rule = cd.rules[k]
    sym = cd.symbols
    state = _state_at(r, i)
    plan = _action_at(r, i)
    terminal = plan is None
    step = i + 1 if not terminal else r.length
    shown = [s for s in rule.deps if state[s] is not UNKNOWN]
    values = assignments(sym, state, shown)
    if unknown:
        msg = (f"{rule.name} cannot be shown to hold: {unknown_clause(unknown, r.reasons)}"
               + (f" (at {plan.text})" if plan is not None else " (at the end of the plan)"))
    elif how == "open":
        msg = "the plan ends before the rule is satisfied" + (f" ({values})" if values else "")
    elif how == "late":
        d = rule.deadline
        msg = (f"{plan.text} lets more than {d.bound_s:g} s pass after {d.trigger_text} without "
               f"{d.response_text}" if plan is not None and d is not None
               else "the response is late")
    elif terminal:
        msg = f"the plan ends with {values}" if values else "the plan ends in a violating state"
    else:
        involved = any(cd.atoms[g].kind == "action" and (plan.A[0] >> cd.atoms[g].cond) & 1
                       for g in rule.atoms)
        if not values:
            msg = f"{plan.text} violates the rule"
        elif involved:
            msg = f"{plan.text} while {values}"
        else:
            msg = f"{values} before {plan.text}"
    out.add(Finding("ltl", rule.name, step, msg, state, rule.formula, rule.source, unknown))
