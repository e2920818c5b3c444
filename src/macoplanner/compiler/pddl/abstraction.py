"""Which numbers matter: the thresholds the spec compares each number against.

A number only matters through the comparisons made with it (conditions, guards, mode
predicates, LTLf atoms, the task's goal) and the range limits every write must respect. So:

* a timer — a variable that only ever grows (`+= $seconds`, `+= 1`, reset by `= const`, or a
  copy of another timer) and is compared with constants — behaves the same for every value
  above the largest threshold it is compared with: those values are merged into one
  representative (`merge_above`, `representative`), which keeps the explored state space
  finite although timers are unbounded (`stopped_s` = 3600 s and 90000 s are one state).
  Range limits far above that threshold (a day, 10^7 s) are then checked by the verifier on
  the real values of the plan (re-verification never trusts the abstraction);
* every other number keeps its exact value (setpoints, temperatures): the device only ever
  writes finitely many of them (constants, the knob values of `grounding`);
* the thresholds say where a `wait` must be able to end (`wait_targets`): exactly at a
  threshold where `>=`/`<`/`==` flip, just past it where `>`/`<=` flip.

The lowered conditions of the checker (`semantics.conditions`) are the only input; nothing here
re-reads the spec.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.conditions import FLIP

Affine = tuple[float, float]
#: ops whose truth changes between just below T and T itself, and between T and just above.
AT_OPS = frozenset({">=", "<", "==", "!="})
HEADROOM_FACTOR = 20.0
PAST_OPS = frozenset({">", "<=", "==", "!="})


@dataclass
class Comparisons:
    """Every numeric comparison of the device (and the goal), normalized to `x op c`."""

    const: dict[int, dict[float, set[str]]] = field(default_factory=dict)  # slot → c → ops
    peers: list[tuple[int, Affine, str, int, Affine]] = field(default_factory=list)
    with_arg: dict[int, dict[float, set[str]]] = field(default_factory=dict)  # arg k → c → ops
    slot_arg: set[int] = field(default_factory=set)  # slots compared with an action argument

    def add_const(self, slot: int, op: str, c: float) -> None:
        self.const.setdefault(slot, {}).setdefault(c, set()).add(op)


def _affine(term: tuple[Any, ...]) -> Affine:
    return term[2] or (1.0, 0.0)


def _normalize(op: str, aff: Affine, c: float) -> tuple[str, float] | None:
    """a·x + b op c  →  x op' c'."""
    a, b = aff
    if a == 0:
        return None
    return (op if a > 0 else FLIP[op]), (c - b) / a


def collect(conds: Iterable[tuple[Any, ...]], numeric: set[int]) -> Comparisons:
    out = Comparisons()
    stack = list(conds)
    while stack:
        c = stack.pop()
        tag = c[0]
        if tag == "not":
            stack.append(c[1])
        elif tag in ("and", "or"):
            stack.extend(c[1])
        elif tag == "cmp":
            _comparison(out, c[1], c[2], c[3], numeric)
    return out


def _comparison(out: Comparisons, op: str, left: Any, right: Any, numeric: set[int]) -> None:
    if left[0] == "const" and right[0] != "const":
        left, right, op = right, left, FLIP[op]
    if left[0] == "slot" and left[1] not in numeric:
        return
    if right[0] == "slot" and right[1] not in numeric:
        return
    if left[0] == "slot" and right[0] == "const":
        if isinstance(right[1], bool) or not isinstance(right[1], int | float):
            return
        n = _normalize(op, _affine(left), float(right[1]))
        if n is not None:
            out.add_const(left[1], n[0], n[1])
    elif left[0] == "slot" and right[0] == "slot":
        out.peers.append((left[1], _affine(left), op, right[1], _affine(right)))
    elif left[0] == "arg" and right[0] == "const":
        if isinstance(right[1], int | float) and not isinstance(right[1], bool):
            n = _normalize(op, _affine(left), float(right[1]))
            if n is not None:
                out.with_arg.setdefault(left[1], {}).setdefault(n[1], set()).add(n[0])
    elif "arg" in (left[0], right[0]) and "slot" in (left[0], right[0]):
        out.slot_arg.add(left[1] if left[0] == "slot" else right[1])


@dataclass(frozen=True)
class NumberInfo:
    """How one numeric slot is abstracted."""

    slot: int
    cuts: tuple[float, ...]  # constants it is compared with (own comparisons), sorted
    ops: dict[float, frozenset[str]]
    timer: bool  # only grows; may be merged above its largest threshold
    merge_above: float | None  # values strictly above are all `representative`
    representative: float | None
    epsilon: float  # how far past a threshold "just past" is
    finite: frozenset[float] | None  # every value it can take, when only constants are written


@dataclass
class Numbers:
    """The abstraction of one device's state for one initial state and set of enforced
    constraints: which slots matter at all, and how numbers are merged."""

    info: dict[int, NumberInfo]
    comparisons: Comparisons
    writes: dict[int, list[tuple[str, tuple[Any, ...]]]]
    ignored: dict[int, Any] = field(default_factory=dict)  # irrelevant slot → its x0 value
    limits: list[tuple[int, float, float]] = field(default_factory=list)  # enforced ranges

    def canonical(self, values: list[Any]) -> list[Any]:
        """The representative state: slots nothing enforced depends on keep their initial
        value, merged timers take their representative."""
        out = values
        for i, v0 in self.ignored.items():
            if values[i] != v0:
                if out is values:
                    out = list(values)
                out[i] = v0
        for i, n in self.info.items():
            if i in self.ignored:
                continue
            if n.merge_above is None:
                continue
            v = values[i]
            if v > n.merge_above and v != n.representative:
                if out is values:
                    out = list(values)
                out[i] = n.representative
        return out


def _writes(cd: CompiledDevice) -> dict[int, list[tuple[str, tuple[Any, ...]]]]:
    out: dict[int, list[tuple[str, tuple[Any, ...]]]] = {}
    for group in [a.effects for a in cd.actions] + [a.effects for a in cd.autos]:
        for e in group:
            out.setdefault(e.slot, []).append((e.op, e.value))
    return out


def _grows(op: str, term: tuple[Any, ...]) -> bool | None:
    """True: the write only increases the value; False: it may decrease it; None: it sets a
    new value (a reset)."""
    tag = term[0]
    if op == "=":
        return None
    sign = 1.0 if op == "+=" else -1.0
    if tag == "const":
        return sign * float(term[1]) >= 0
    if tag == "arg" and term[1] == 2:
        return sign * _affine(term)[0] > 0
    return False


def focus(cd: CompiledDevice, roots: Iterable[tuple[Any, ...]], slots: Iterable[int] = ()
          ) -> tuple[set[int], list[tuple[Any, ...]]]:
    """The cone of influence of `roots` (lowered conditions) and `slots`: every slot they read,
    closed under the writes that can change them (the effect's `when` and value, and for an
    automatic transition its trigger), and the conditions involved. Slots outside it cannot
    change the truth of any root condition, whatever they hold, so an exploration may forget
    them; thresholds only come from the conditions involved."""
    from macoplanner.compiler.semantics.conditions import deps

    roots = list(roots)
    need: set[int] = set(slots)
    for c in roots:
        need |= deps(c)
    writers: dict[int, list[tuple[frozenset[int], list[tuple[Any, ...]]]]] = {}
    for rule in cd.actions:
        for e in rule.effects:
            conds = [cd.conds[e.when]] if e.when is not None else []
            d = deps(e.value).union(*(deps(c) for c in conds))
            writers.setdefault(e.slot, []).append((d, conds))
    for au in cd.autos:
        trig = cd.conds[au.when]
        for e in au.effects:
            conds = [trig] + ([cd.conds[e.when]] if e.when is not None else [])
            d = deps(e.value).union(*(deps(c) for c in conds))
            writers.setdefault(e.slot, []).append((d, conds))
    stack = list(need)
    while stack:
        i = stack.pop()
        for d, _ in writers.get(i, ()):
            for j in d:
                if j not in need:
                    need.add(j)
                    stack.append(j)
    involved = list(roots)
    seen = {id(c) for c in involved}
    for i in sorted(need):
        for _, conds in writers.get(i, ()):
            for c in conds:
                if id(c) not in seen:
                    seen.add(id(c))
                    involved.append(c)
    return need, involved


def analyse(cd: CompiledDevice, x0: list[Any], conds: Iterable[tuple[Any, ...]] | None = None,
            relevant: set[int] | None = None,
            limits: Iterable[tuple[int, float, float]] = ()) -> Numbers:
    """The abstraction of `cd`'s numbers from the initial state `x0`, with the thresholds of
    `conds` (default: every condition of the device); slots outside `relevant` are
    forgotten."""
    sym = cd.symbols
    numeric = {i for i, s in enumerate(sym.slots) if s.type == "number"}
    comps = collect(cd.conds if conds is None else conds, numeric)
    writes = _writes(cd)

    finite: dict[int, frozenset[float]] = {}
    for i in numeric:
        ws = writes.get(i, [])
        if all(op == "=" and t[0] == "const" for op, t in ws):
            finite[i] = frozenset({float(x0[i]), *(float(t[1]) for _, t in ws)})

    # A timer grows and is reset to constants or copied from another timer.
    parent = {i: i for i in numeric}

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    timer: dict[int, bool] = {}
    for i in numeric:
        if i in finite:
            continue
        ok = i not in comps.slot_arg
        for op, t in writes.get(i, []):
            g = _grows(op, t)
            if g is False:
                ok = False
            elif g is None and t[0] not in ("const",):
                if t[0] == "slot" and _affine(t) == (1.0, 0.0) and t[1] in numeric:
                    parent[find(i)] = find(t[1])
                else:
                    ok = False
        timer[i] = ok
    groups: dict[int, list[int]] = {}
    for i in timer:
        groups.setdefault(find(i), []).append(i)
    for members in groups.values():  # a copy from a non-timer spoils the whole group
        if not all(timer.get(m, False) for m in members):
            for m in members:
                timer[m] = False

    cuts: dict[int, set[float]] = {i: set(comps.const.get(i, {})) for i in numeric}
    for a, aff_a, _op, b, aff_b in comps.peers:
        for x, y, aff_x, aff_y in ((a, b, aff_a, aff_b), (b, a, aff_b, aff_a)):
            if y in finite:  # x compared with one of y's finitely many values
                for v in finite[y]:
                    yv = aff_y[0] * v + aff_y[1]
                    if aff_x[0] != 0:
                        cuts[x].add((yv - aff_x[1]) / aff_x[0])
            elif x in timer:
                timer[x] = False  # two unbounded numbers compared: keep both exact
                for m in groups.get(find(x), [x]):
                    timer[m] = False

    # Merging is exact for every comparison, not for a range limit far above the thresholds:
    # there the merged value stands in for real values that a long enough wait pushes past
    # the limit. Such limits are a day or more away in practice; a timer that starts within
    # HEADROOM_FACTOR times the largest timer threshold of its upper limit stays exact.
    tops = [max(cuts[i]) for i in timer if timer[i] and cuts[i]]
    headroom = HEADROOM_FACTOR * max([*tops, 1.0])
    upper: dict[int, float] = {}
    for lim in cd.limits:
        upper[lim.slot] = min(upper.get(lim.slot, float("inf")), lim.hi)
    info: dict[int, NumberInfo] = {}
    for i in sorted(numeric):
        own = comps.const.get(i, {})
        ops = {c: frozenset(v) for c, v in own.items()}
        group = groups.get(find(i), [i]) if i in timer else [i]
        gcuts = sorted({c for m in group for c in cuts[m]})
        eps = _epsilon(gcuts)
        merge = rep = None
        near = any(upper.get(m, float("inf")) - max(float(x0[m]), gcuts[-1] if gcuts else 0.0)
                   < headroom for m in group)
        if timer.get(i) and not near:
            if gcuts:
                merge, rep = gcuts[-1], gcuts[-1] + eps
            else:  # compared with nothing: every value is the same for the spec
                merge, rep = float("-inf"), float(x0[i])
        info[i] = NumberInfo(i, tuple(sorted(own)), ops, bool(timer.get(i)), merge, rep, eps,
                             finite.get(i))
    ignored = ({} if relevant is None else
               {i: x0[i] for i in range(len(sym.slots)) if i not in relevant})
    return Numbers(info, comps, writes, ignored, list(limits))


def _epsilon(cuts: list[float]) -> float:
    """A step past a threshold that never skips the next one: 1 (second, unit), or half the
    smallest gap between two thresholds."""
    gaps = [b - a for a, b in zip(cuts, cuts[1:], strict=False) if b > a]
    return min([1.0, *(g / 2 for g in gaps)])
