"""The symbolic rollout f̂ (docs/spec-language.md, "The action model").

One plan step u in state x:

1. every action rule whose pattern matches u applies; its `requires` are preconditions on x;
2. the built-in effect: toggle/rotate set the control's setting (bound or implicit state);
   `verify(c)` checks c in x; wait and move_to have none;
3. all `set` effects of the matching rules are evaluated on x and applied together (a rule
   effect on the same variable overrides the built-in setting; two different `=` on one
   variable, or `=` together with `+=`, is a spec error); `when` guards are evaluated on x;
4. automatic transitions fire to a fixpoint: repeatedly the first `auto` (spec order) whose
   `when` holds and whose effects change the state; more than `MAX_AUTO_FIRINGS` is a cycle.

Checks that belong to one step happen here: preconditions, safety clauses (pre-action state),
verify steps, and parameter/range limits on every value written (rotate value, effect result,
auto effect). The rollout stops at the first step with a failing precondition: what the device
does then is not modelled, so nothing after it can be trusted (fail-closed); the violations
found up to and including that step are reported. The trace keeps every micro-state (after the
action's effects, after each auto transition) for the Safety-FSM replay.

With unknown values (three-valued view) an effect whose `when` is unknown, or an auto whose
trigger is unknown, makes the variables it would change unknown.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from macoplanner.checker.conditions import NO_ACTION
from macoplanner.checker.findings import (
    Finding,
    Findings,
    assignments,
    unknown_clause,
    unknown_names,
)
from macoplanner.checker.linked import StepPlan, View
from macoplanner.checker.patterns import Action
from macoplanner.checker.values import UNKNOWN, value_text

MAX_AUTO_FIRINGS = 100
_MISSING = object()


class SpecModelError(Exception):
    """The spec's action model cannot be executed (conflicting effects, an auto cycle): the
    spec, not the plan, is at fault (exit 2)."""


@dataclass(slots=True)
class StepTrace:
    plan: StepPlan
    before: list[Any]
    after_action: list[Any]
    autos: list[tuple[int, list[Any]]]  # (auto index, state after it)

    @property
    def after(self) -> list[Any]:
        return self.autos[-1][1] if self.autos else self.after_action


@dataclass
class Rollout:
    x0: list[Any]
    steps: list[StepTrace]
    labels: list[Any]  # one letter per trace position that has an action (pre-action state)
    findings: Findings
    three_valued: bool
    reasons: dict[str, str] = field(default_factory=dict)  # unknown variable → why
    stopped: int | None = None  # the step whose precondition failed
    stopped_plan: StepPlan | None = None
    length: int = 0  # the plan's number of steps

    @property
    def final(self) -> list[Any]:
        return self.steps[-1].after if self.steps else self.x0

    def state_before(self, step: int) -> list[Any]:
        """The pre-action state of 1-based `step` (x_{step-1})."""
        if step <= 1:
            return self.x0
        return self.steps[step - 2].after


def rollout(view: View, actions: list[Action], x0: list[Any],
            reasons: dict[str, str] | None = None) -> Rollout:
    """Roll `actions` out from `x0`; per-step findings go into the result's `findings`."""
    out = Findings()
    sym = view.linked.cd.symbols
    reasons = reasons or {}
    plans = view.plans
    label = view.label
    steps: list[StepTrace] = []
    labels: list[Any] = []
    s = x0
    r = Rollout(x0, steps, labels, out, view.three_valued, reasons, length=len(actions))
    for k, act in enumerate(actions, 1):
        p = plans.get(act) or view.plan(act)
        A = p.A
        labels.append(label(s, A))
        failed = False
        for fn, req, rule in p.requires:
            v = fn(s, A)
            if v is not True:
                failed = True
                _precondition(out, sym, k, s, p, req, rule, v, view, reasons)
        for fn, clause in p.safety:
            v = fn(s, A)
            if v is not False:
                _safety(out, sym, k, s, p, clause, v, view, reasons)
        if p.verify is not None:
            v = p.verify(s, A)
            if v is not True:
                _verify(out, sym, k, s, p, v, reasons)
        if p.builtin is not None and p.builtin[0] in view.limits:
            _limits(out, view, k, s, p.builtin[0], p.builtin[1], p.text)
        if failed:
            r.stopped, r.stopped_plan = k, p
            break
        ns = s
        if p.builtin is not None:
            slot, val = p.builtin
            if s[slot] != val:
                ns = s.copy()
                ns[slot] = val
        if p.effects:
            ns = apply_effects(p.effects, s, ns, A, True, view, out, k, p.text)
        autos: list[tuple[int, list[Any]]] = []
        after_action = ns
        if view.autos:
            ns = _fixpoint(view, ns, autos, out, k)
        steps.append(StepTrace(p, s, after_action, autos))
        s = ns
    return r


def apply_effects(effects: tuple[Any, ...], s: list[Any], base: list[Any], A: tuple[Any, ...],
                  certain: bool | None, view: View, out: Findings, step: int,
                  what: str) -> list[Any]:
    """Apply simultaneous effects evaluated on `s` over `base` (s with the built-in effect);
    returns `base` itself when nothing changes. `certain` None: the whole group is unsure."""
    assigned: dict[int, Any] = {}
    deltas: dict[int, Any] = {}
    unsure: set[int] = set()
    for slot, op, vfn, wfn, _eff in effects:
        w: bool | None = certain
        if wfn is not None:
            wv = wfn(s, A)
            if wv is False:
                continue
            if wv is None:
                w = None
        v = vfn(s, A)
        if op == "=":
            prev = assigned.get(slot, _MISSING)
            if prev is not _MISSING and prev != v:
                raise SpecModelError(
                    f"{what} sets {view.linked.cd.symbols.slots[slot].name} to two different "
                    f"values at once ({value_text(prev)} and {value_text(v)})")
            assigned[slot] = v
        else:
            if v is not UNKNOWN and op == "-=":
                v = -v
            d = deltas.get(slot, 0.0)
            deltas[slot] = UNKNOWN if (v is UNKNOWN or d is UNKNOWN) else d + v
        if w is None:
            unsure.add(slot)
    if not assigned and not deltas:
        return base
    new = base
    for slot, v in assigned.items():
        if slot in deltas:
            raise SpecModelError(
                f"{what} both sets and changes {view.linked.cd.symbols.slots[slot].name}")
        new = _write(new, base, slot, v, slot in unsure)
    for slot, d in deltas.items():
        cur = s[slot]
        v = UNKNOWN if (cur is UNKNOWN or d is UNKNOWN) else cur + d
        new = _write(new, base, slot, v, slot in unsure)
    if new is not base:
        for slot in (*assigned, *deltas):
            if slot in view.limits:
                _limits(out, view, step, s, slot, new[slot], what)
    return new


def _write(new: list[Any], base: list[Any], slot: int, v: Any, unsure: bool) -> list[Any]:
    if unsure and v != base[slot]:
        v = UNKNOWN
    if new[slot] == v and (new[slot] is UNKNOWN) == (v is UNKNOWN):
        return new
    if new is base:
        new = base.copy()
    new[slot] = v
    return new


def _fixpoint(view: View, s: list[Any], autos: list[tuple[int, list[Any]]], out: Findings,
              step: int) -> list[Any]:
    fired = 0
    while True:
        for i, (wfn, effects, auto) in enumerate(view.autos):
            w = wfn(s, NO_ACTION)
            if w is False:
                continue
            new = apply_effects(effects, s, s, NO_ACTION, None if w is None else True, view,
                                out, step, f"auto {auto.name}")
            if new is s:
                continue
            autos.append((i, new))
            s = new
            fired += 1
            if fired > MAX_AUTO_FIRINGS:
                names = [view.autos[j][2].name for j, _ in autos[-6:]]
                raise SpecModelError(
                    "automatic transitions do not reach a fixpoint (more than "
                    f"{MAX_AUTO_FIRINGS} firings at step {step}; last: {' -> '.join(names)})")
            break
        else:
            return s


# ------------------------------------------------------------------ findings of one step


def _unknown_part(sym: Any, s: list[Any], slots: Any, reasons: dict[str, str]) -> tuple[
        str, tuple[str, ...]]:
    names = unknown_names(sym, s, slots)
    return (unknown_clause(names, reasons) if names else "a value is unknown"), names


def _precondition(out: Findings, sym: Any, k: int, s: list[Any], p: StepPlan, req: Any,
                  rule: Any, v: Any, view: View, reasons: dict[str, str]) -> None:
    from macoplanner.checker.conditions import deps

    cond = view.linked.cd.conds[req.cond]
    dep = deps(cond)
    if v is None:
        why, names = _unknown_part(sym, s, dep, reasons)
        msg = f"{p.text} requires {req.text}, which cannot be checked: {why}"
    else:
        names = ()
        msg = f"{p.text} requires {req.text}"
        if req.message:
            msg += f": {req.message}"
        if dep:
            msg += f" (now {assignments(sym, s, dep)})"
    out.add(Finding("precondition", f"precondition:{rule.pattern_text}", k, msg, s,
                    f"requires {req.text}", req.source, names))


def _safety(out: Findings, sym: Any, k: int, s: list[Any], p: StepPlan, clause: Any, v: Any,
            view: View, reasons: dict[str, str]) -> None:
    from macoplanner.checker.conditions import deps

    dep = deps(view.linked.cd.conds[clause.trigger])
    if v is None:
        why, names = _unknown_part(sym, s, dep, reasons)
        msg = f"{p.text} is forbidden when {clause.trigger_text}, which cannot be ruled out: {why}"
    else:
        names = ()
        msg = f"{p.text} is forbidden when {clause.trigger_text}"
        if dep:
            msg += f" (now {assignments(sym, s, dep)})"
    out.add(Finding("safety", clause.name, k, msg, s, clause.text, clause.source, names))


def _verify(out: Findings, sym: Any, k: int, s: list[Any], p: StepPlan, v: Any,
            reasons: dict[str, str]) -> None:
    from macoplanner.checker.conditions import deps

    cond_text = p.action.condition or ""
    dep = deps(p.verify_cond) if p.verify_cond is not None else frozenset()
    if v is None:
        why, names = _unknown_part(sym, s, dep, reasons)
        msg = f"{p.text} cannot be confirmed: {why}"
    else:
        names = ()
        msg = f"{p.text} fails in the predicted state"
        if dep:
            msg += f" ({assignments(sym, s, dep)})"
    out.add(Finding("verify", f"verify:{cond_text}", k, msg, s, cond_text, None, names))


def _limits(out: Findings, view: View, k: int, s: list[Any], slot: int, value: Any,
            what: str) -> None:
    info = view.linked.cd.symbols.slots[slot]
    for lim in view.limits[slot]:
        if value is UNKNOWN:
            msg = (f"{what} gives {info.name} a value that depends on unknown values, so "
                   f"{lim.text} cannot be checked")
        elif lim.lo <= value <= lim.hi:
            continue
        else:
            msg = f"{what} gives {info.name} = {value_text(value, info.unit)}, outside {lim.text}"
        out.add(Finding("parameter", lim.rule, k, msg, s, lim.text, lim.source,
                        (info.name,) if value is UNKNOWN else ()))
