"""Modes and Safety FSMs, statically.

An FSM's modes are the ones it names (initial, sources, targets). They must be declared modes
(E023), reachable from the initial mode through the transition graph (E020), mutually
exclusive over the typed state space (E021) and, ideally, cover it (E022, a warning: a state in
no mode is outside the FSM). Mode definitions must not be cyclic (E024).
"""

from __future__ import annotations

from collections import deque

from macoplanner.compiler.lint import modespace
from macoplanner.compiler.lint.context import Lint, location_text
from macoplanner.compiler.lint.source import Where
from macoplanner.compiler.lint.types import Types
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.span import Span

MAX_OVERLAP_REPORTS = 10


def check_fsms(lint: Lint, types: Types) -> None:
    for m in lint.device.modes:
        types.condition(m.predicate)
    cyclic = _cycles(lint)
    for f in lint.device.fsms:
        _fsm(lint, types, f, cyclic)


def _mode_refs(lint: Lint, e: X.Expr, modes: set[str]) -> set[str]:
    """Modes a predicate uses; in `engine == STOPPED`, STOPPED is a value, not the mode."""
    out = set()
    for a in X.atoms_of(e):
        if isinstance(a, X.Ref) and a.name in modes:
            out.add(a.name)
        elif isinstance(a, X.Cmp):
            for x, other in ((a.left, a.right), (a.right, a.left)):
                if not isinstance(x, X.Ref) or x.name not in modes:
                    continue
                d = lint.symbols.domain(other.name) if isinstance(other, X.Ref) else None
                if d is not None and d.type == "enum" and x.name in d.values:
                    continue
                out.add(x.name)
    return out


def _cycles(lint: Lint) -> set[str]:
    """Modes on a definition cycle; each cycle is reported once, at its first mode."""
    names = {m.name for m in lint.device.modes}
    graph = {m.name: _mode_refs(lint, m.predicate, names) for m in lint.device.modes}
    by_name = {m.name: m for m in lint.device.modes}
    on_cycle: set[str] = set()
    for start in graph:
        if start in on_cycle:
            continue
        path = _path_back(graph, start)
        if path:
            on_cycle.update(path)
            m = by_name[start]
            lint.report("E024", lint.item_name(m), f"mode {start} is defined in terms of "
                        "itself", "the cycle is " + " -> ".join([*path, start]))
    return on_cycle


def _path_back(graph: dict[str, set[str]], start: str) -> list[str] | None:
    """A path start → ... → start, if one exists (breadth-first, shortest)."""
    prev: dict[str, str] = {}
    queue = deque([start])
    seen = {start}
    while queue:
        n = queue.popleft()
        for m in sorted(graph.get(n, ())):
            if m == start:
                path = [n]
                while path[-1] != start:
                    path.append(prev[path[-1]])
                return list(reversed(path))
            if m not in seen:
                seen.add(m)
                prev[m] = n
                queue.append(m)
    return None


def _fsm(lint: Lint, types: Types, f: M.Fsm, cyclic: set[str]) -> None:
    modes = {m.name: m for m in lint.device.modes}

    def known(name: str, where: Where | Span | None) -> bool:
        if name in modes:
            return True
        s = lint.symbols.get(name)
        lint.report("E023", where, f"'{name}' is not a mode"
                    + (f" (it is a {s.kind})" if s else ""),
                    lint.suggest(name, modes) or "declare it: mode NAME = CONDITION")
        return False

    initial_ok = f.initial is not None and known(
        f.initial, lint.at(f, "initial"))
    if f.initial is None:
        lint.report("E023", lint.item_name(f), f"fsm {f.name} declares no initial mode",
                    "add `initial MODE` to its body")
    for t in f.transitions:
        for i, s in enumerate(t.sources):
            known(s, lint.at(t, f"sources.{i}"))
        known(t.target, lint.at(t, "target"))
        if t.trigger is not None:
            types.pattern(t.trigger)
        types.condition(t.guard)
    names = list(dict.fromkeys(
        ([f.initial] if f.initial else [])
        + [n for t in f.transitions for n in (*t.sources, t.target)]))
    names = [n for n in names if n in modes]
    if initial_ok:
        _reachability(lint, f, names)
    if names and not cyclic & set(names):
        _exclusive_and_covering(lint, f, [modes[n] for n in names])


def _reachability(lint: Lint, f: M.Fsm, names: list[str]) -> None:
    assert f.initial is not None
    succ: dict[str, set[str]] = {}
    for t in f.transitions:
        for s in t.sources:
            succ.setdefault(s, set()).add(t.target)
    seen = {f.initial}
    queue = deque([f.initial])
    while queue:
        for m in sorted(succ.get(queue.popleft(), ())):
            if m not in seen:
                seen.add(m)
                queue.append(m)
    for n in names:
        if n in seen:
            continue
        t = next(t for t in f.transitions if n in t.sources or n == t.target)
        role = f"sources.{t.sources.index(n)}" if n in t.sources else "target"
        lint.report("E020", lint.at(t, role), f"mode {n} of fsm {f.name} cannot be "
                    f"reached from its initial mode {f.initial}",
                    f"no transition leads into {n} from a reachable mode")


def _exclusive_and_covering(lint: Lint, f: M.Fsm, modes: list[M.Mode]) -> None:
    try:
        formulas, slots = modespace.modes_of(lint.device, [m.name for m in modes])
        result = modespace.analyse(formulas, slots)
    except modespace.Unsupported:
        return  # a predicate the type checks already reported, or one we cannot decide
    order = [s.name for s in lint.device.states] + [c.name for c in lint.device.controls]
    where = lint.item_name(f)
    by_name = {m.name: m for m in modes}
    for (a, b), x in list(result.overlaps.items())[:MAX_OVERLAP_REPORTS]:
        lint.report("E021", where, f"modes {a} and {b} of fsm {f.name} can hold at once",
                    "both hold when " + modespace.show(x, slots, order),
                    (f"mode {a} is declared at {location_text(by_name[a].span)}",
                     f"mode {b} is declared at {location_text(by_name[b].span)}"))
    if result.uncovered is not None:
        lint.report("E022", where, f"some states are in no mode of fsm {f.name}",
                    "for example " + (modespace.show(result.uncovered, slots, order)
                                      or "every state"))
