"""Plan steps as normalized actions, and action patterns matched against them.

A step is normalized once (`Action`): a toggle/rotate value is a position name or a number in
the unit of the control's setting, a wait carries its seconds, a verify its condition text.
Every action pattern of a device (action rules, safety clauses, FSM triggers, LTLf action
atoms, patterns inside conditions) gets an index in one `PatternTable`; the set of patterns an
action matches is a bit mask computed once per distinct action, so that rule selection,
safety clauses and action atoms all agree on what "matches" means.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from macoplanner.compiler.semantics.symtab import Symbols
from macoplanner.compiler.semantics.unitconv import UnitTable
from macoplanner.compiler.semantics.values import fmt_number, value_text

# (primitive, target kind, target, value kind, value): target kind is "none" (no argument
# list), "name", "any" (`*`) or "kind" (`any button`); value kind "none", "any" (`*`),
# "pos" (a position name) or "num" ((number, unit) as written).
PatternKey = tuple[str, str, str | None, str, Any]


class Action(NamedTuple):
    """One normalized plan step; hashable, so it keys the per-action caches."""

    primitive: str
    target: str | None = None
    value: str | float | None = None  # position, or number in the setting's unit
    seconds: float | None = None
    condition: str | None = None  # verify: the condition's canonical text

    def text(self, symbols: Symbols | None = None) -> str:
        if self.primitive == "verify":
            return f"verify({self.condition})"
        if self.primitive == "wait":
            return f"wait({fmt_number(self.seconds or 0.0)} s)"
        if self.value is None:
            return f"{self.primitive}({self.target})"
        unit = None
        if isinstance(self.value, float) and symbols is not None and self.target:
            c = symbols.controls.get(self.target)
            if c is not None:
                unit = c.value_unit(symbols.slots)
        return f"{self.primitive}({self.target}, {value_text(self.value, unit)})"


def pattern_key(p: Any) -> PatternKey:
    """An IR `Pattern` as a hashable key."""
    from macoplanner.ir_schema import expr as X

    t = p.target
    if t is None:
        tk, tv = "none", None
    elif isinstance(t, X.TargetName):
        tk, tv = "name", t.name
    elif isinstance(t, X.TargetAny):
        tk, tv = "any", None
    else:
        tk, tv = "kind", t.control_kind
    v = p.value
    if v is None:
        vk, vv = "none", None
    elif isinstance(v, X.Wildcard):
        vk, vv = "any", None
    elif isinstance(v, X.Ref):
        vk, vv = "pos", v.name
    else:
        vk, vv = "num", (v.value, v.unit)
    return (p.primitive, tk, tv, vk, vv)


def key_text(k: PatternKey) -> str:
    prim, tk, tv, vk, vv = k
    if tk == "none":
        return prim
    args = [tv if tk == "name" else "*" if tk == "any" else f"any {tv}"]
    if vk == "any":
        args.append("*")
    elif vk == "pos":
        args.append(vv)
    elif vk == "num":
        args.append(fmt_number(vv[0]) + (f" {vv[1]}" if vv[1] else ""))
    return f"{prim}({', '.join(args)})"


class PatternTable:
    """Pattern keys ↔ indices (bit positions)."""

    def __init__(self, keys: list[PatternKey] | None = None) -> None:
        self.keys: list[PatternKey] = list(keys or [])
        self._index = {k: i for i, k in enumerate(self.keys)}

    def index(self, p: Any) -> int:
        k = p if isinstance(p, tuple) else pattern_key(p)
        i = self._index.get(k)
        if i is None:
            i = self._index[k] = len(self.keys)
            self.keys.append(k)
        return i

    def __getstate__(self) -> list[PatternKey]:
        return self.keys

    def __setstate__(self, keys: list[PatternKey]) -> None:
        self.__init__(keys)  # type: ignore[misc]


SETTING_PRIMITIVES = frozenset({"toggle", "rotate"})


def _same_setting(prim: str, a: Action) -> bool:
    """`toggle(C, P)` and `rotate(C, P)` to a named position are one operator command (set C
    to P): a rule written with one primitive must also catch the other (fail-closed)."""
    return prim in SETTING_PRIMITIVES and a.primitive in SETTING_PRIMITIVES and isinstance(
        a.value, str)


def matches(k: PatternKey, a: Action, symbols: Symbols, units: UnitTable) -> bool:
    """Whether action `a` matches pattern `k` (wildcards `*`, `any KIND`)."""
    prim, tk, tv, vk, vv = k
    if prim != a.primitive and not _same_setting(prim, a):
        return False
    if tk == "name" and a.target != tv:
        return False
    if tk == "kind":
        c = symbols.controls.get(a.target or "")
        if c is None or c.kind != tv:
            return False
    if vk in ("none", "any"):
        return True
    if vk == "pos":
        return a.value == vv
    c = symbols.controls.get(a.target or "")
    angles = isinstance(a.value, str) and c is not None and bool(c.angles)
    if not isinstance(a.value, float) and not angles:
        return False
    unit = c.value_unit(symbols.slots) if c is not None else None
    try:
        want = units.convert(vv[0], vv[1], unit)
    except ValueError:
        return False
    if angles:  # an angle in a pattern means the position it points at, as a step's does
        assert c is not None
        return c.position_at(want) == a.value
    assert isinstance(a.value, float)
    return abs(want - a.value) <= 1e-9 * max(1.0, abs(want))


def match_bits(table: PatternTable, a: Action, symbols: Symbols, units: UnitTable) -> int:
    bits = 0
    for i, k in enumerate(table.keys):
        if matches(k, a, symbols, units):
            bits |= 1 << i
    return bits
