"""Safety-FSM replay (docs/spec-language.md, "Modes and Safety FSMs").

The mode of every state of the rollout is computed: the state before a step, after the
action's effects, and after each automatic transition. A change of mode m → m' must match a
transition from m to m' whose trigger is the step's action (for the change the action's own
effects make) or `auto` (for a change an automatic transition makes), and whose guard holds
in the state before that change. The first illegal change of each FSM is reported, with a
readable reason. A state in no mode of the FSM is outside it: entering or leaving the FSM's
modes is a change the table must allow like any other, while moving between two states that
are both outside it is no mode change at all. The FSM's `initial` mode is not imposed on the
plan's initial state (a plan may start from any mode); it serves reachability analyses.
"""

from __future__ import annotations

import itertools
from typing import Any

from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.conditions import NO_ACTION
from macoplanner.compiler.semantics.findings import Finding, Findings, unknown_clause, unknown_names
from macoplanner.compiler.semantics.linked import View
from macoplanner.compiler.semantics.rollout import Rollout
from macoplanner.compiler.semantics.values import UNKNOWN


def mode_name(f: Any, m: int | None) -> str:
    if m is None:
        return "(any mode)"
    if m == -1:
        return "(no mode)"
    if m == -2:
        return "(several modes)"
    return f.modes[m]


MAX_COMPLETIONS = 256


def replay(view: View, r: Rollout, out: Findings) -> None:
    if not view.three_valued:
        _replay2(view, r, out)
        return
    cd = view.linked.cd
    for j, f in enumerate(cd.fsms):
        mode = view.modes[j]
        auto_table = view.fsm_auto[j]
        m_prev = mode(r.x0, NO_ACTION)
        done = False
        for k, st in enumerate(r.steps, 1):
            changes: list[tuple[list[Any], int | None, frozenset[int]]] = [
                (st.after_action, None, st.written)]
            changes.extend((state, ai, w) for ai, state, w in st.autos)
            prev = st.before
            for state, ai, written in changes:
                if state is prev:
                    continue
                m = mode(state, NO_ACTION)
                if view.three_valued and (m is None or m_prev is None):
                    msg, names = _judge_unknown(view, f, j, st, ai, prev, state, written,
                                                r.reasons, auto_table)
                elif m != m_prev or m == -2:
                    msg, names = _judge(view, f, j, st, ai, prev, m_prev, m, r.reasons,
                                        auto_table)
                else:
                    msg = None
                if msg is not None:
                    table_from = m_prev if isinstance(m_prev, int) else None
                    out.add(Finding("fsm", f.name, k, msg, st.before, _table_text(f, table_from),
                                    _source(f, st, j, m_prev, m, ai, auto_table), names))
                    done = True
                    break
                prev, m_prev = state, m
            if done:
                break


def _replay2(view: View, r: Rollout, out: Findings) -> None:
    """The replay when every value is known: modes are plain indices."""
    cd = view.linked.cd
    for j, f in enumerate(cd.fsms):
        mode = view.modes[j]
        auto_table = view.fsm_auto[j]
        m_prev = mode(r.x0, NO_ACTION)
        for k, st in enumerate(r.steps, 1):
            prev = st.before
            a = st.after_action
            if a is not prev:
                m = mode(a, NO_ACTION)
                if (m != m_prev or m == -2) and _report2(view, f, j, k, st, None, prev, m_prev,
                                                         m, r, out, auto_table):
                    break
                m_prev, prev = m, a
            if st.autos and _autos2(view, f, j, k, st, prev, m_prev, r, out, auto_table):
                break
            if st.autos:
                m_prev = mode(st.after, NO_ACTION)


def _autos2(view: View, f: Any, j: int, k: int, st: Any, prev: list[Any], m_prev: int,
            r: Rollout, out: Findings, auto_table: Any) -> bool:
    mode = view.modes[j]
    for ai, state, _w in st.autos:
        m = mode(state, NO_ACTION)
        if (m != m_prev or m == -2) and _report2(view, f, j, k, st, ai, prev, m_prev, m, r,
                                                 out, auto_table):
            return True
        prev, m_prev = state, m
    return False


def _report2(view: View, f: Any, j: int, k: int, st: Any, ai: int | None, before: list[Any],
             m: int, m2: int, r: Rollout, out: Findings, auto_table: Any) -> bool:
    msg, names = _judge(view, f, j, st, ai, before, m, m2, r.reasons, auto_table)
    if msg is None:
        return False
    out.add(Finding("fsm", f.name, k, msg, st.before, _table_text(f, m),
                    _source(f, st, j, m, m2, ai, auto_table), names))
    return True


def _domain(info: Any) -> tuple[Any, ...]:
    if info.type == "enum":
        return info.values
    return (False, True) if info.type == "bool" else ()


def _judge_unknown(view: View, f: Any, j: int, st: Any, ai: int | None, before: list[Any],
                   after: list[Any], written: frozenset[int], reasons: dict[str, str],
                   auto_table: dict[tuple[int, int], list[Any]]) -> tuple[str | None,
                                                                         tuple[str, ...]]:
    """Judge a change whose modes unknown values leave open, under every completion of the
    unknown enum/bool variables. A variable the change did not write keeps its (unknown)
    value on both sides; one it wrote may differ. Unknown numbers (or too many completions)
    fall back to every mode not ruled out on either side (an over-approximation)."""
    cd = view.linked.cd
    slots = cd.symbols.slots
    mode = view.modes[j]
    ub = [i for i in sorted(f.deps) if before[i] is UNKNOWN]
    ua = [i for i in sorted(f.deps) if after[i] is UNKNOWN]
    shared = [i for i in ub if i in ua and i not in written]
    only_b = [i for i in ub if i not in shared]
    only_a = [i for i in ua if i not in shared]
    places = ([("both", i) for i in shared] + [("before", i) for i in only_b]
              + [("after", i) for i in only_a])
    domains = [_domain(slots[i]) for _, i in places]
    size = 1
    for d in domains:
        size *= max(len(d), 1)
    pairs: dict[tuple[int, int], list[list[Any]]] = {}
    if all(domains) and size <= MAX_COMPLETIONS:
        for combo in itertools.product(*domains):
            b, a = before.copy(), after.copy()
            for (where, i), v in zip(places, combo, strict=True):
                if where != "after":
                    b[i] = v
                if where != "before":
                    a[i] = v
            mb, ma = mode(b, NO_ACTION), mode(a, NO_ACTION)
            pairs.setdefault((-3 if mb is None else mb, -3 if ma is None else ma), []).append(b)
    else:
        def cands(s: list[Any]) -> list[int]:
            m = mode(s, NO_ACTION)
            if m is not None:
                return [m]
            return [k for k, c in enumerate(f.mode_conds)
                    if C.eval3(cd.conds[c], s, NO_ACTION) is not False] + [-1]
        for mb in cands(before):
            for ma in cands(after):
                pairs.setdefault((mb, ma), []).append(before)
    found: list[tuple[str, tuple[str, ...]]] = []
    for (mb, ma), befores in sorted(pairs.items()):
        if mb == ma and mb != -2:
            continue
        for b in befores:
            msg, names = _judge(view, f, j, st, ai, b, mb, ma, reasons, auto_table)
            if msg is not None:
                found.append((msg, names))
                break
    if not found:
        return None, ()
    # a change the table lacks says more than a guard that cannot be evaluated
    msg, names = next((x for x in found if "cannot be checked" not in x[0]), found[0])
    if "cannot be checked" not in msg:
        names = tuple(sorted(set(unknown_names(cd.symbols, before, f.deps))
                             | set(unknown_names(cd.symbols, after, f.deps))))
        msg += f", which cannot be ruled out: {unknown_clause(names, reasons)}"
    return msg, names


def _judge(view: View, f: Any, j: int, st: Any, ai: int | None, before: list[Any],
           m: int, m2: int, reasons: dict[str, str],
           auto_table: dict[tuple[int, int], list[Any]]) -> tuple[str | None, tuple[str, ...]]:
    """None if the change m → m2 is legal, else the reason it is not; guards are evaluated
    on `before`, the state before the change."""
    sym = view.linked.cd.symbols
    cause = st.plan.text if ai is None else f"auto transition {view.autos[ai][2].name}"
    if m == -3 or m2 == -3:  # still open after completion (unknown numbers): fail closed
        return (f"the mode of {f.name} around {cause} cannot be determined", ())
    if m == -2 or m2 == -2:
        return (f"{cause} leads through a state that is in several modes of {f.name} at once "
                "(its modes must be mutually exclusive)", ())
    head = f"mode change {mode_name(f, m)} → {mode_name(f, m2)} by {cause}"
    if m == -1 or m2 == -1:
        return (f"{head} is not in the table of {f.name}", ())
    table = st.plan.fsm[j] if ai is None else auto_table
    candidates = table.get((m, m2), [])
    A = st.plan.A if ai is None else NO_ACTION
    if not candidates:
        return (f"{head} is not in the table of {f.name}", ())
    unknown = None
    for guard, t in candidates:
        if guard is None:
            return None, ()
        v = guard(before, A)
        if v is True:
            return None, ()
        if v is None:
            unknown = t
    if unknown is not None:
        from macoplanner.compiler.semantics.conditions import deps

        names = unknown_names(sym, before, deps(view.linked.cd.conds[unknown.guard]))
        why = unknown_clause(names, reasons) if names else "a value is unknown"
        return (f"{head} needs {unknown.guard_text}, which cannot be checked: {why}", names)
    guards = " or ".join(t.guard_text for _, t in candidates)
    return (f"{head} needs {guards}, which is false before the change", ())


def _table_text(f: Any, m: int | None) -> str:
    """The legal mode changes out of mode `m` (all of them if it is not a mode)."""
    ts = [t for t in f.transitions if m is None or m < 0 or m in t.sources]
    if not ts:
        return f"fsm {f.name}: no transition leaves {mode_name(f, m)}"
    return f"fsm {f.name}: " + "; ".join(t.text for t in ts)


def _source(f: Any, st: Any, j: int, m: Any, m2: Any, ai: int | None,
            auto_table: dict[tuple[int, int], list[Any]]) -> Any:
    """The provenance of the transition whose guard failed, else the FSM's."""
    if isinstance(m, int) and isinstance(m2, int) and m >= 0 and m2 >= 0:
        table = st.plan.fsm[j] if ai is None else auto_table
        cands = table.get((m, m2))
        if cands:
            return cands[0][1].source or f.source
    return f.source
