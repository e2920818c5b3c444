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

from typing import Any

from macoplanner.checker.conditions import NO_ACTION
from macoplanner.checker.findings import Finding, Findings, unknown_clause, unknown_names
from macoplanner.checker.linked import View
from macoplanner.checker.rollout import Rollout


def mode_name(f: Any, m: int | None) -> str:
    if m is None:
        return "(any mode)"
    if m == -1:
        return "(no mode)"
    if m == -2:
        return "(several modes)"
    return f.modes[m]


def replay(view: View, r: Rollout, out: Findings) -> None:
    cd = view.linked.cd
    three = view.three_valued
    for j, f in enumerate(cd.fsms):
        mode = view.modes[j]
        auto_table = view.fsm_auto[j]
        deps = tuple(f.deps)
        prev = r.x0
        m_prev = mode(prev, NO_ACTION)
        done = False
        for k, st in enumerate(r.steps, 1):
            changes: list[tuple[list[Any], int | None]] = [(st.after_action, None)]
            changes.extend((state, ai) for ai, state in st.autos)
            prev = st.before
            for state, ai in changes:
                if state is prev:
                    continue
                if three and all(prev[i] is state[i] or prev[i] == state[i] for i in deps):
                    prev = state  # the FSM's variables did not change: no mode change
                    continue
                m = mode(state, NO_ACTION)
                if m != m_prev or m == -2 or isinstance(m, frozenset):
                    msg, names = _judge_all(view, f, j, st, ai, prev, state, m_prev, m,
                                            r.reasons, auto_table)
                    if msg is not None:
                        out.add(Finding("fsm", f.name, k, msg, st.before,
                                        _table_text(f, m_prev if isinstance(m_prev, int)
                                                    else None),
                                        _source(f, st, j, m_prev, m, ai, auto_table), names))
                        done = True
                        break
                prev, m_prev = state, m
            if done:
                break


def _judge_all(view: View, f: Any, j: int, st: Any, ai: int | None, before: list[Any],
               after: list[Any], m: Any, m2: Any, reasons: dict[str, str],
               auto_table: dict[tuple[int, int], list[Any]]) -> tuple[str | None, tuple[str, ...]]:
    """Judge every possible mode change when unknown values leave the modes open."""
    firsts = sorted(m) if isinstance(m, frozenset) else [m]
    seconds = sorted(m2) if isinstance(m2, frozenset) else [m2]
    found: list[tuple[str, tuple[str, ...]]] = []
    for a in firsts:
        for b in seconds:
            if a == b and a != -2:
                continue
            msg, names = _judge(view, f, j, st, ai, before, after, a, b, reasons, auto_table)
            if msg is not None:
                found.append((msg, names))
    if not found:
        return None, ()
    # a change the table lacks says more than a guard that cannot be evaluated
    msg, names = next((x for x in found if "cannot be checked" not in x[0]), found[0])
    if (len(firsts) > 1 or len(seconds) > 1) and "cannot be checked" not in msg:
        sym = view.linked.cd.symbols
        names = tuple(sorted(set(unknown_names(sym, before, f.deps))
                             | set(unknown_names(sym, after, f.deps))))
        msg += f", which cannot be ruled out: {unknown_clause(names, reasons)}"
    return msg, names


def _judge(view: View, f: Any, j: int, st: Any, ai: int | None, before: list[Any],
           after: list[Any], m: int, m2: int, reasons: dict[str, str],
           auto_table: dict[tuple[int, int], list[Any]]) -> tuple[str | None, tuple[str, ...]]:
    """None if the change m → m2 is legal, else the reason it is not."""
    sym = view.linked.cd.symbols
    cause = st.plan.text if ai is None else f"auto transition {view.autos[ai][2].name}"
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
        from macoplanner.checker.conditions import deps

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
