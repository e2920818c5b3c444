"""Deciding mode predicates over the typed state space: overlaps and coverage.

Mode predicates are decided on the checker's own lowered conditions (`semantics.conditions`:
names bound to state slots, units converted, LEDs and modes used inside predicates expanded),
so lint reasons about exactly what the verifier evaluates. Over enum and bool variables, and
number variables compared only with constants, the state space is enumerated and each point
evaluated with the conditions' interpreter: each number variable takes one representative
value per interval cut by its constants, which decides every comparison with a constant
exactly. Comparisons between two state variables, or a space too large to enumerate, go to z3
(imported only then).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.symtab import SlotInfo
from macoplanner.ir_schema import expr as X

if TYPE_CHECKING:
    from macoplanner.ir_schema import model as M

ENUMERATION_LIMIT = 50_000

Value = str | bool | float
Witness = dict[str, Value]  # slot name → value


class Unsupported(Exception):
    """A predicate the decision procedure cannot read (already reported by the type checks)."""


def modes_of(device: M.Device, names: list[str]) -> tuple[dict[str, C.LCond], tuple[SlotInfo, ...]]:
    """The lowered predicates of `names` and the device's slots; Unsupported when some mode
    or LED of the device does not lower (the type checks report why)."""
    from macoplanner.compiler.semantics.compiled import definitions

    sym, ok = definitions(device)
    if not ok or any(n not in sym.modes for n in names):
        raise Unsupported("a definition does not lower")
    return {n: sym.modes[n] for n in names}, sym.slots


def _walk(f: C.LCond) -> Iterator[C.LCond]:
    stack = [f]
    while stack:
        g = stack.pop()
        yield g
        if g[0] == "not":
            stack.append(g[1])
        elif g[0] in ("and", "or"):
            stack.extend(g[1])


def _representatives(v: SlotInfo, constants: set[float]) -> list[Value]:
    """One value per region of the number line cut by `constants`, inside the range."""
    if v.type == "bool":
        return [False, True]
    if v.type == "enum":
        return list(v.values)
    cs = sorted(constants)
    lo, hi = v.range if v.range is not None else (None, None)
    points: set[float] = set(cs)
    points.update((a + b) / 2 for a, b in itertools.pairwise(cs))
    if cs:
        points.add(cs[0] - 1 if lo is None else lo)
        points.add(cs[-1] + 1 if hi is None else hi)
    else:
        points.add(0.0 if lo is None else lo)
    return sorted(p for p in points if (lo is None or p >= lo) and (hi is None or p <= hi))


@dataclass
class Analysis:
    """Witnesses: for each overlapping pair of modes, and for a state in no mode."""

    overlaps: dict[tuple[str, str], Witness]
    uncovered: Witness | None


def _threshold(g: C.LCond) -> tuple[int, float] | None:
    """(slot, c) for a comparison `a·x + b op const` of a number: x is cut at (const - b)/a."""
    left, right = g[2], g[3]
    if left[0] == "const":
        left, right = right, left
    if left[0] != "slot" or right[0] != "const" or left[2] is None:
        return None
    a, b = left[2]
    return (left[1], (right[1] - b) / a) if a else None


def analyse(modes: dict[str, C.LCond], slots: tuple[SlotInfo, ...]) -> Analysis:
    nodes = [g for f in modes.values() for g in _walk(f)]
    if any(g[0] in ("pat", "arg") for g in nodes):
        raise Unsupported("action pattern")
    used = sorted(frozenset().union(*(C.deps(f) for f in modes.values())),
                  key=lambda i: slots[i].name)
    consts: dict[int, set[float]] = {i: set() for i in used}
    mixed = False
    for g in nodes:
        if g[0] == "cmp":
            cut = _threshold(g)
            if cut is not None:
                consts[cut[0]].add(cut[1])
            elif g[2][0] == g[3][0] == "slot" and slots[g[2][1]].type == "number":
                mixed = True
    domains = [_representatives(slots[i], consts[i]) for i in used]
    size = 1
    for d in domains:
        size *= max(1, len(d))
    if mixed or size > ENUMERATION_LIMIT:
        return _analyse_z3(modes, {i: slots[i] for i in used})
    names = list(modes)
    overlaps: dict[tuple[str, str], Witness] = {}
    uncovered: Witness | None = None
    pairs_total = len(names) * (len(names) - 1) // 2
    x: list[Any] = [None] * len(slots)
    for combo in itertools.product(*domains):
        for i, v in zip(used, combo, strict=True):
            x[i] = v
        holding = [n for n in names if C.eval3(modes[n], x)]
        if not holding and uncovered is None:
            uncovered = _witness(x, used, slots)
        for a, b in itertools.combinations(holding, 2):
            if (a, b) not in overlaps:
                overlaps[(a, b)] = _witness(x, used, slots)
        if uncovered is not None and len(overlaps) == pairs_total:
            break
    return Analysis(overlaps, uncovered)


def _witness(x: list[Any], used: list[int], slots: tuple[SlotInfo, ...]) -> Witness:
    return {slots[i].name: x[i] for i in used}


def _analyse_z3(modes: dict[str, C.LCond], vars: dict[int, SlotInfo]) -> Analysis:
    import z3

    zs: dict[int, Any] = {}
    solver = z3.Solver()
    for i, v in vars.items():
        if v.type == "bool":
            zs[i] = z3.Bool(v.name)
        elif v.type == "enum":
            zs[i] = z3.Int(v.name)
            solver.add(zs[i] >= 0, zs[i] < len(v.values))
        else:
            zs[i] = z3.Real(v.name)
            if v.range is not None:
                solver.add(zs[i] >= v.range[0], zs[i] <= v.range[1])

    def term(t: C.Term, other: C.Term) -> Any:
        if t[0] == "slot":
            z = zs[t[1]]
            if t[2] is None:
                return z
            return z3.RealVal(t[2][0]) * z + z3.RealVal(t[2][1])
        v = t[1]
        if isinstance(v, bool):
            return z3.BoolVal(v)
        if isinstance(v, str):  # an enum value: its index among the other side's values
            if other[0] != "slot":
                raise Unsupported("constant comparison")
            return vars[other[1]].values.index(v)
        return z3.RealVal(v)

    def enc(f: C.LCond) -> Any:
        tag = f[0]
        if tag == "const":
            return z3.BoolVal(f[1])
        if tag == "truth":
            return zs[f[1]]
        if tag == "cmp":
            left, right = f[2], f[3]
            if left[0] == right[0] == "slot" and vars[left[1]].type == "enum":
                raise Unsupported("two enums compared")
            return C.CMP[f[1]](term(left, right), term(right, left))
        if tag == "not":
            return z3.Not(enc(f[1]))
        args = [enc(g) for g in f[1]]
        return z3.And(*args) if tag == "and" else z3.Or(*args)

    encoded = {n: enc(f) for n, f in modes.items()}

    def witness(goal: Any) -> Witness | None:
        solver.push()
        solver.add(goal)
        try:
            if solver.check() != z3.sat:
                return None
            m = solver.model()
            out: Witness = {}
            for i, v in vars.items():
                val = m.eval(zs[i], model_completion=True)
                if v.type == "bool":
                    out[v.name] = z3.is_true(val)
                elif v.type == "enum":
                    out[v.name] = v.values[val.as_long()]
                else:
                    out[v.name] = float(val.as_fraction())
            return out
        finally:
            solver.pop()

    overlaps = {}
    for a, b in itertools.combinations(encoded, 2):
        w = witness(z3.And(encoded[a], encoded[b]))
        if w is not None:
            overlaps[(a, b)] = w
    uncovered = witness(z3.Not(z3.Or(*encoded.values()))) if encoded else None
    return Analysis(overlaps, uncovered)


def show(x: Witness, slots: tuple[SlotInfo, ...], order: list[str]) -> str:
    """`engine = RUNNING, load = ON, temp_c = 15 degC` in declaration order."""
    units = {s.name: s.unit for s in slots}

    def val(n: str, v: Value) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            unit = units[n]
            return X.fmt_number(float(f"{v:.9g}")) + (f" {unit}" if unit else "")
        return str(v)

    rank = {n: i for i, n in enumerate(order)}
    return ", ".join(f"{n} = {val(n, x[n])}" for n in sorted(x, key=lambda n: rank.get(n, 1e9)))
