"""Procedures (T) instantiated from a state into plans (docs/spec-language.md, "Procedures").

Instantiating a procedure from a state = the sequence of its steps whose `when` holds in the
state reached so far, each step advanced with the same rollout f̂ the verifier uses. Along
the way the procedure's own conditions are evaluated on the predicted states: `pre` before the
first step, a step's `pre` before it and `post` after it, the procedure's `post` at the end.
A `guard C then …` whose C holds after its step takes the exception branch: `abort` ends the
instantiation, `goto N` continues at step N (bounded), `run P` continues with procedure P
instantiated from the state reached and ends this one. A step whose precondition fails ends
the instantiation there (nothing after it can be predicted); the verifier reports why.
`retry` only matters at execution time.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.compiler.semantics.plans import normalize_call
from macoplanner.compiler.semantics.rollout import rollout
from macoplanner.compiler.semantics.values import UNKNOWN

if TYPE_CHECKING:
    from macoplanner.ir_schema import model as M

MAX_STEPS = 500
MAX_DEPTH = 8


@dataclass
class Instance:
    actions: list[Action] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)  # procedure conditions that fail
    ended_by: str | None = None  # why the instantiation ended early, if it did


def instantiate(linked: LinkedDevice, device: M.Device, name: str, x0: list[Any]) -> Instance:
    """The plan procedure `name` of the IR `device` makes from state `x0`."""
    out = Instance()
    _run(linked, device, name, x0, out, 0)
    return out


def _holds(linked: LinkedDevice, expr: Any, s: list[Any]) -> bool | None:
    cd = linked.cd
    return C.eval3(C.Lowerer(cd.symbols, cd.units).lower(expr), s)


def _run(linked: LinkedDevice, device: M.Device, name: str, s: list[Any], out: Instance,
         depth: int) -> list[Any]:
    from macoplanner.ir_schema import expr as X

    proc = next((p for p in device.procedures if p.name == name), None)
    if proc is None:
        raise KeyError(name)
    view = linked.view(UNKNOWN in s)
    if proc.pre is not None and _holds(linked, proc.pre, s) is not True:
        out.problems.append(f"{name}: pre {X.to_text(proc.pre)} does not hold at the start")
    steps = list(proc.steps)
    position = {st.index: i for i, st in enumerate(steps)}
    i = 0
    while i < len(steps):
        if len(out.actions) >= MAX_STEPS:
            out.ended_by = f"{name}: more than {MAX_STEPS} steps (a goto loop?)"
            return s
        st = steps[i]
        if st.when is not None and _holds(linked, st.when, s) is not True:
            i += 1
            continue
        if st.pre is not None and _holds(linked, st.pre, s) is not True:
            out.problems.append(f"{name} step {st.index}: pre {X.to_text(st.pre)} does not "
                                "hold before the step")
        action = normalize_call(linked, st.action)
        out.actions.append(action)
        r = rollout(view, [action], s)
        if r.stopped is not None:
            out.ended_by = f"{name} step {st.index}: a precondition of the action fails"
            return s
        s = r.final
        if st.post is not None and _holds(linked, st.post, s) is not True:
            out.problems.append(f"{name} step {st.index}: post {X.to_text(st.post)} does not "
                                "hold after the step")
        if st.guard is not None and _holds(linked, st.guard.condition, s) is True:
            b = st.guard.branch
            if b.kind == "abort":
                out.ended_by = f"{name} step {st.index}: guard {X.to_text(st.guard.condition)} "
                out.ended_by += "holds, abort"
                out.problems.append(out.ended_by)
                return s
            if b.kind == "goto" and b.step in position:
                i = position[b.step]
                continue
            if b.kind == "run" and b.procedure is not None:
                if depth >= MAX_DEPTH:
                    out.ended_by = f"{name}: procedures nested more than {MAX_DEPTH} deep"
                    return s
                return _run(linked, device, b.procedure, s, out, depth + 1)
        i += 1
    if proc.post is not None and _holds(linked, proc.post, s) is not True:
        out.problems.append(f"{name}: post {X.to_text(proc.post)} does not hold at the end")
    return s
