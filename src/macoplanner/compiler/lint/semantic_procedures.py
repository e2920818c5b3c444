"""E065: every manual procedure, run from its precondition state, must pass the verifier.

A procedure is the manual's own plan; if the spec's rules reject it, the spec contradicts the
manual, and the diagnostic cites both: the procedure's provenance and the violated rule's.

The precondition state is taken from the spec's own tests first: a `test ... run PROC expect
accepted` gives the state the author knows the procedure starts from (`given`), so each such
test's state is used. A procedure without one starts from the spec's defaults changed as
little as possible to satisfy its `pre`: z3 over the typed state, trying sets of the
variables `pre` reads by increasing size in declaration order (so the answer is
deterministic), and preferring whole numbers where the model allows them.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from typing import Any

from macoplanner.compiler.lint.semantic_context import DeviceContext
from macoplanner.compiler.lint.semantic_z3 import StateSpace, real
from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.abstraction import given_document
from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.values import fmt_number, value_text
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import model as M


def check_procedures(ctx: DeviceContext) -> None:
    for proc in ctx.device.procedures:
        for label, x0 in precondition_states(ctx.cd, ctx.space, ctx.device, proc):
            if _judge(ctx, proc, label, x0):
                break


def precondition_states(cd: CompiledDevice, space: StateSpace, device: M.Device,
                        proc: M.Procedure) -> Iterator[tuple[str, Any]]:
    """(where the state comes from, Abs() state) for each state the procedure starts from."""
    from macoplanner.compiler.semantics.abstraction import abstract
    from macoplanner.compiler.semantics.plans import InputError

    tests = [t for t in device.tests if t.run == proc.name and t.expect == "accepted"]
    for t in tests:
        try:
            yield f"the state of test {t.name}", abstract(cd, given_document(t))
        except InputError:
            continue
    if tests:
        return
    found = minimal_state(cd, space, proc.pre)
    if found is None:
        return
    x, changed = found
    slots = cd.symbols.slots
    if not changed:
        label = "the spec's default state"
    else:
        label = "the default state with " + ", ".join(
            f"{slots[i].name} = {value_text(v, slots[i].unit)}" for i, v in changed.items())
    yield label, abstract(cd, {slots[i].name: _doc_value(v, slots[i].unit)
                               for i, v in changed.items()})


def _doc_value(v: Any, unit: str | None) -> Any:
    if isinstance(v, float):
        return fmt_number(v) + (f" {unit}" if unit else "")
    return v


def minimal_state(cd: CompiledDevice, space: StateSpace, pre: Any
                  ) -> tuple[list[Any], dict[int, Any]] | None:
    """The defaults with the fewest variables changed so that `pre` holds, as (state,
    {slot: new value}); None if no typed state satisfies it."""
    x = list(cd.defaults)
    if pre is None:
        return x, {}
    lowered = C.Lowerer(cd.symbols, cd.units).lower(pre)
    if C.eval3(lowered, x) is True:
        return x, {}
    z3 = space.z3
    cands = sorted(C.deps(lowered))
    solver = z3.Solver()
    solver.add(space.cond(lowered), *space.domains(cands))
    for k in range(1, len(cands) + 1):
        for combo in itertools.combinations(cands, k):
            solver.push()
            for s in cands:
                if s not in combo:
                    solver.add(space.var(s) == _z3_value(space, s, x[s]))
            if solver.check() == z3.sat:
                model = solver.model()
                solver.pop()
                values = {s: space.value(model, s) for s in combo}
                for s, v in values.items():
                    x[s] = v
                _round_numbers(cd, lowered, x, values)
                return x, {s: x[s] for s in combo if x[s] != cd.defaults[s]}
            solver.pop()
    return None


def _z3_value(space: StateSpace, slot: int, v: Any) -> Any:
    info = space.sym.slots[slot]
    if info.type == "bool":
        return space.z3.BoolVal(bool(v))
    if info.type == "enum":
        return space.z3.IntVal(space.value_id(v))
    return real(float(v))


def _round_numbers(cd: CompiledDevice, lowered: Any, x: list[Any],
                   values: dict[int, Any]) -> None:
    """Whole numbers where they still satisfy the condition (17.5 -> 18 or 17)."""
    for s, v in values.items():
        if cd.symbols.slots[s].type != "number" or float(v).is_integer():
            continue
        for candidate in (float(round(v)), float(int(v)), float(int(v) + 1)):
            old = x[s]
            x[s] = candidate
            rng = cd.symbols.slots[s].range
            inside = rng is None or rng[0] <= candidate <= rng[1]
            if inside and C.eval3(lowered, x) is True:
                break
            x[s] = old


# ------------------------------------------------------------------ judging one run


def _judge(ctx: DeviceContext, proc: M.Procedure, label: str, x0: Any) -> bool:
    """Report E065 if the procedure run from `x0` is rejected; True if reported."""
    from macoplanner.compiler.semantics.plans import InputError
    from macoplanner.compiler.semantics.procedures import instantiate
    from macoplanner.compiler.semantics.rollout import SpecModelError

    try:
        inst = instantiate(ctx.linked, ctx.device, proc.name, list(x0.values))
        result = ctx.verify(ctx.linked, inst.actions, x0)
    except (InputError, SpecModelError, KeyError):
        return False
    if result.accepted:
        return False
    sym = ctx.cd.symbols
    f = result.findings[0]
    more = len(result.findings) - 1
    plan = "; ".join(f"{i}. {a.text(sym)}" for i, a in enumerate(inst.actions, 1))
    msg = (f"procedure {proc.name} \"{proc.title}\" is rejected when run from {label}: "
           f"{f.kind} {f.rule} at step {f.step}: {f.message}"
           + (f" (and {more} more violation{'s' if more > 1 else ''})" if more else ""))
    related = []
    if proc.provenance is not None:
        related.append(f"the manual's procedure: {_cite(proc.provenance.file, proc.provenance.lines, proc.provenance.quote)}")
    seen: set[tuple[str, str]] = set()
    for g in result.findings:
        if (g.kind, g.rule) in seen:
            continue
        seen.add((g.kind, g.rule))
        where = _spec_location(ctx, g.kind, g.rule)
        cite = _cite(*g.source) if g.source is not None else "no manual provenance"
        related.append(f"violated {g.kind} {g.rule} at step {g.step}"
                       + (f" ({where})" if where else "") + f": {cite}")
    ctx.lint.report("E065", ctx.lint.item_name(proc), msg,
                    f"the plan the procedure gives: {plan or '(no steps)'}", related)
    return True


def _cite(file: str, lines: tuple[int, int], quote: str | None) -> str:
    span = f"{lines[0]}" if lines[0] == lines[1] else f"{lines[0]}-{lines[1]}"
    return f"{file}:{span}" + (f" \"{quote}\"" if quote else "")


def _spec_location(ctx: DeviceContext, kind: str, rule: str) -> str | None:
    d = ctx.device
    items: list[Any] = {"ltl": list(d.rules), "safety": list(d.safety), "fsm": list(d.fsms),
                        "parameter": [*d.parameters, *d.states, *d.controls]}.get(kind, [])
    if kind == "precondition":
        text = rule.removeprefix("precondition:")
        items = [a for a in d.actions if X.pattern_text(a.pattern) == text]
        return ctx.where_text(items[0]) if items else None
    item = next((i for i in items if getattr(i, "name", None) == rule), None)
    return ctx.where_text(item) if item is not None else None
