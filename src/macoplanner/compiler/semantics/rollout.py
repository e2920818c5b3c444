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
auto effect). The rollout stops at the first step with a failing precondition, or with an angle
at no position of a positional control (between detents, outside the rotation range): what
the device does then is not modelled, so nothing after it can be trusted (fail-closed); the violations
found up to and including that step are reported. The trace keeps every micro-state (after the
action's effects, after each auto transition) for the Safety-FSM replay.

With unknown values (three-valued view) an effect whose `when` is unknown, or an auto whose
trigger is unknown, makes the variables it would change unknown.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from macoplanner.compiler.semantics.conditions import NO_ACTION
from macoplanner.compiler.semantics.findings import (
    Finding,
    Findings,
    assignments,
    unknown_clause,
    unknown_names,
)
from macoplanner.compiler.semantics.linked import StepPlan, View
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.compiler.semantics.values import UNKNOWN, value_text
from macoplanner.grammar.diagnostics import UnusableInput

MAX_AUTO_FIRINGS = 100
_NONE: frozenset[int] = frozenset()


class SpecModelError(UnusableInput):
    """The spec's action model cannot be executed (conflicting effects, an auto cycle): the
    spec, not the plan, is at fault (exit 2)."""


@dataclass(slots=True)
class StepTrace:
    plan: StepPlan
    before: list[Any]
    after_action: list[Any]
    autos: list[tuple[int, list[Any], frozenset[int]]]  # (auto, state after it, slots written)
    written: frozenset[int] = frozenset()  # slots the action's effects wrote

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


def rollout(view: View, actions: list[Action], x0: list[Any],
            reasons: dict[str, str] | None = None) -> Rollout:
    """Roll `actions` out from `x0`; per-step findings go into the result's `findings`."""
    out = Findings()
    sym = view.linked.cd.symbols
    reasons = reasons or {}
    plans = view.plans
    label = view.label
    limits = view.limits
    three = view.three_valued
    has_autos = bool(view.autos)
    steps: list[StepTrace] = []
    labels: list[Any] = []
    s = x0
    r = Rollout(x0, steps, labels, out, three, reasons, length=len(actions))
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
                _verify(out, sym, k, s, p, v, view, reasons)
        if p.fault is not None:
            failed = True
            _angle(out, sym, k, s, p)
        builtin = p.builtin
        if builtin is not None and builtin[0] in limits:
            _limits(out, view, k, s, builtin[0], builtin[1], p.text)
        if failed:
            r.stopped, r.stopped_plan = k, p
            break
        ns = s
        if builtin is not None:
            slot, val = builtin
            if s[slot] != val:
                ns = s.copy()
                ns[slot] = val
        written = p.builtin_written
        if p.effects:
            if p.fx is None:
                ns, w = effects(p.effects, s, ns, A, view, out, k, p.text)
                if three:  # only three-valued replay asks which unknown values were written
                    written = written | w
            else:
                hits: list[int] = []
                base = ns
                ns = p.fx(s, A, base, hits)
                if hits:  # every value written is checked, changed or not (docs)
                    env = view.envelope
                    for slot in hits:
                        lo, hi = env[slot]
                        if not lo <= ns[slot] <= hi:
                            _limits(out, view, k, s, slot, ns[slot], p.text)
        autos: list[tuple[int, list[Any], frozenset[int]]] = []
        after_action = ns
        # x0 need not be a fixpoint; every later state is, so a step that changes nothing
        # cannot make an auto fire
        if has_autos and (ns is not s or k == 1):
            ns = (_fixpoint3 if three else _fixpoint2)(view, ns, autos, out, k, s)
        steps.append(StepTrace(p, s, after_action, autos, written))
        s = ns
    return r


def _conflict(view: View, what: str, slot: int, detail: str) -> SpecModelError:
    name = view.linked.cd.symbols.slots[slot].name
    return SpecModelError(f"{what} {detail.format(name=name)}")


def effects(effects: tuple[Any, ...], s: list[Any], base: list[Any], A: tuple[Any, ...],
            view: View, out: Findings, step: int, what: str, pre: list[Any] | None = None,
            certain: bool | None = True) -> tuple[list[Any], frozenset[int]]:
    """Simultaneous effects, evaluated on `s`, written over `base` (s with the built-in
    effect), in the view's logic: returns the new state (`base` itself when no value changes)
    and the slots written, which matter when values are unknown (an unknown value that is
    written may have changed). Three-valued, an effect whose `when` is unknown (or, `certain`
    None, an auto whose trigger is unknown) makes the value it would change unknown; on known
    values both logics compute the same state."""
    values: dict[int, Any] = {}
    ops: dict[int, str] = {}
    unsure: set[int] = set()
    for slot, op, vfn, wfn, _eff in effects:
        sure = certain
        if wfn is not None:
            w = wfn(s, A)
            if w is None:
                sure = None
            elif not w:
                continue
        v = vfn(s, A)
        seen = ops.get(slot)
        if op == "=":
            if seen is not None:
                if seen != "=":
                    raise _conflict(view, what, slot, "both sets and changes {name}")
                if values[slot] != v:
                    raise _conflict(view, what, slot, f"sets {{name}} to two different values "
                                    f"at once ({value_text(values[slot])} and {value_text(v)})")
        else:
            if seen == "=":
                raise _conflict(view, what, slot, "both sets and changes {name}")
            cur = values[slot] if seen is not None else s[slot]
            v = (UNKNOWN if cur is UNKNOWN or v is UNKNOWN
                 else cur + v if op == "+=" else cur - v)
        ops[slot] = op if op == "=" else "+"
        values[slot] = v
        if sure is None:
            unsure.add(slot)
    if not values:
        return base, _NONE
    new = base
    for slot, v in values.items():
        new = _write(new, base, slot, v, slot in unsure)
    limits = view.limits  # every value written is checked, whether it changed or not
    for slot in values:
        if slot in limits:
            _limits(out, view, step, pre or s, slot, new[slot], what)
    return new, frozenset(values)


def _write(new: list[Any], base: list[Any], slot: int, v: Any, unsure: bool) -> list[Any]:
    if unsure and v != base[slot]:
        v = UNKNOWN
    if new[slot] == v and (new[slot] is UNKNOWN) == (v is UNKNOWN):
        return new
    if new is base:
        new = base.copy()
    new[slot] = v
    return new


def _too_many(view: View, autos: list[Any], step: int) -> SpecModelError:
    names = [view.autos[j][2].name for j, _, _ in autos[-6:]]
    return SpecModelError("automatic transitions do not reach a fixpoint (more than "
                          f"{MAX_AUTO_FIRINGS} firings at step {step}; last: "
                          f"{' -> '.join(names)})")


def _fixpoint2(view: View, s: list[Any], autos: list[tuple[int, list[Any], frozenset[int]]],
               out: Findings, step: int, pre: list[Any]) -> list[Any]:
    """Fire autos to a fixpoint (two-valued): `first_auto(s, i)`, generated, is the first
    auto from index i on whose trigger holds."""
    first = view.first_auto
    table = view.autos
    fxs = view.auto_fx
    fired = 0
    i = first(s, 0)
    while i >= 0:
        fx = fxs[i]
        if fx is not None:
            hits: list[int] = []
            new = fx(s, NO_ACTION, s, hits)
            if hits and new is not s:
                env = view.envelope
                for slot in hits:
                    lo, hi = env[slot]
                    if not lo <= new[slot] <= hi:
                        _limits(out, view, step, pre, slot, new[slot],
                                f"auto {table[i][2].name}")
        else:
            new = effects(table[i][1], s, s, NO_ACTION, view, out, step,
                          f"auto {table[i][2].name}", pre)[0]
        if new is s:
            i = first(s, i + 1)
            continue
        autos.append((i, new, _NONE))
        s = new
        fired += 1
        if fired > MAX_AUTO_FIRINGS:
            raise _too_many(view, autos, step)
        i = first(s, 0)
    return s


def _fixpoint3(view: View, s: list[Any], autos: list[tuple[int, list[Any], frozenset[int]]],
               out: Findings, step: int, pre: list[Any]) -> list[Any]:
    """Fire autos to a fixpoint (three-valued). An auto that writes an unknown value without
    provably changing it may still have changed it: it is recorded once (as a micro-step for
    the FSM replay) but does not restart the search."""
    fired = 0
    maybe: set[int] = set()
    while True:
        for i, (wfn, fx, auto) in enumerate(view.autos):
            w = wfn(s, NO_ACTION)
            if w is False:
                continue
            new, written = effects(fx, s, s, NO_ACTION, view, out, step, f"auto {auto.name}",
                                   pre, None if w is None else True)
            if new is s:
                if i not in maybe and any(s[slot] is UNKNOWN for slot in written):
                    maybe.add(i)
                    s = s.copy()
                    autos.append((i, s, written))
                continue
            autos.append((i, new, written))
            s = new
            fired += 1
            if fired > MAX_AUTO_FIRINGS:
                raise _too_many(view, autos, step)
            break
        else:
            return s


# ------------------------------------------------------------------ findings of one step
# Each rule reports once (its earliest step), so a finding already made is not rebuilt.


def _explain(sym: Any, s: list[Any], dep: Any, v: Any, reasons: dict[str, str], known: str,
             undecided: str, now: str = "now ") -> tuple[str, tuple[str, ...]]:
    """The message of a finding and the unknown values it names: `known`, with the values
    it depends on, when the condition was decided; else `undecided` and why it could not be."""
    if v is None:
        names = unknown_names(sym, s, dep)
        why = unknown_clause(names, reasons) if names else "a value is unknown"
        return f"{undecided}: {why}", names
    return known + (f" ({now}{assignments(sym, s, dep)})" if dep else ""), ()


def _precondition(out: Findings, sym: Any, k: int, s: list[Any], p: StepPlan, req: Any,
                  rule: Any, v: Any, view: View, reasons: dict[str, str]) -> None:
    rid = f"precondition:{rule.pattern_text}"
    dep = view.linked.cond_deps[req.cond]
    known = f"{p.text} requires {req.text}" + (f": {req.message}" if req.message else "")
    msg, names = _explain(sym, s, dep, v, reasons, known,
                          f"{p.text} requires {req.text}, which cannot be checked")
    out.add_always(Finding("precondition", rid, k, msg, s, f"requires {req.text}", req.source,
                           names))


def _safety(out: Findings, sym: Any, k: int, s: list[Any], p: StepPlan, clause: Any, v: Any,
            view: View, reasons: dict[str, str]) -> None:
    if out.has("safety", clause.name):
        return
    known = f"{p.text} is forbidden when {clause.trigger_text}"
    msg, names = _explain(sym, s, view.linked.cond_deps[clause.trigger], v, reasons, known,
                          f"{known}, which cannot be ruled out")
    out.add(Finding("safety", clause.name, k, msg, s, clause.text, clause.source, names))


def _verify(out: Findings, sym: Any, k: int, s: list[Any], p: StepPlan, v: Any, view: View,
            reasons: dict[str, str]) -> None:
    from macoplanner.compiler.semantics.conditions import deps

    cond_text = p.action.condition or ""
    rid = f"verify:{cond_text}"
    if out.has("verify", rid):
        return
    dep = deps(p.verify_cond) if p.verify_cond is not None else frozenset()
    msg, names = _explain(sym, s, dep, v, reasons, f"{p.text} fails in the predicted state",
                          f"{p.text} cannot be confirmed", now="")
    out.add(Finding("verify", rid, k, msg, s, cond_text, None, names))


def _limits(out: Findings, view: View, k: int, s: list[Any], slot: int, value: Any,
            what: str) -> None:
    for lim in view.limits[slot]:
        if value is not UNKNOWN and lim.lo <= value <= lim.hi:
            continue
        if out.has("parameter", lim.rule):
            continue
        info = view.linked.cd.symbols.slots[slot]
        if value is UNKNOWN:
            msg = (f"{what} gives {info.name} a value that depends on unknown values, so "
                   f"{lim.text} cannot be checked")
        else:
            msg = f"{what} gives {info.name} = {value_text(value, info.unit)}, outside {lim.text}"
        out.add(Finding("parameter", lim.rule, k, msg, s, lim.text, lim.source,
                        (info.name,) if value is UNKNOWN else ()))


def _angle(out: Findings, sym: Any, k: int, s: list[Any], p: StepPlan) -> None:
    rule, what = p.fault or ("", "")
    c = sym.controls[p.action.target]
    out.add(Finding("parameter", rule, k, f"{p.text} turns {c.name} {what}", s,
                    f"{c.name} at a position", c.angle_source))
