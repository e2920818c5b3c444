"""The finite action alphabet of the planning task: one ground action per primitive × control
× useful value, and one `wait` per threshold a timer can reach.

* `press(C)` for every control that takes a press; `toggle(C, v)` for every position;
* `rotate(C, v)` for every position of a selector, and for a knob one value per region the
  thresholds cut its range into (the thresholds of its setting, of the variables its action
  rules set from `$value`, of the comparisons those rules make with `$value`, its parameter's
  nominal value and limits, and the values action patterns name);
* `move_to(C)` only where some pattern mentions it (it has no effect, so otherwise it can only
  lengthen a plan);
* `wait` as *duration classes*: "until `start_s` reaches 16 s", "until `rpm` passes 400",
  "until `preheat_s` reaches `preheat_cycle_s`". A class's duration is computed in each state
  from the timers' values and rates (`duration`), so the plan gets concrete seconds.

Which primitives apply to a control, and what matches a pattern, are the checker's
(`ControlInfo.actions`, `patterns.matches`).
"""

from __future__ import annotations

import contextlib
import math
import re
from dataclasses import dataclass
from typing import Any

from macoplanner.compiler.pddl.abstraction import AT_OPS, PAST_OPS, Numbers, collect
from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.conditions import FLIP
from macoplanner.compiler.semantics.linked import View
from macoplanner.compiler.semantics.patterns import Action, matches
from macoplanner.compiler.semantics.values import fmt_number
from macoplanner.ir_schema import kinds as K

_UNIT_WORDS = {"%": "pct", "degC": "degc", "degF": "degf"}


def pddl_name(*parts: str) -> str:
    """A PDDL identifier: lowercase letters, digits and `_`, starting with a letter."""
    text = "_".join(p for p in parts if p)
    text = re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")
    if not text or not text[0].isalpha():
        text = "x_" + text
    return text


def value_word(v: float, unit: str | None) -> str:
    """`30hz`, `0p5s`, `minus10degc`: a number as part of a name."""
    if math.isinf(v):
        return "inf" if v > 0 else "minus_inf"
    text = fmt_number(v).replace("-", "minus").replace(".", "p")
    return text + (_UNIT_WORDS.get(unit, unit).lower() if unit else "")


@dataclass(frozen=True)
class WaitClass:
    """Wait until `slot` reaches (or just passes) a constant or another variable's value."""

    slot: int
    mode: str  # "reach" | "pass"
    target: float | None = None
    peer: int | None = None

    def text(self, cd: CompiledDevice) -> str:
        s = cd.symbols.slots[self.slot]
        goal = (cd.symbols.slots[self.peer].name if self.peer is not None
                else fmt_number(self.target or 0.0) + (f" {s.unit}" if s.unit else ""))
        verb = "reaches" if self.mode == "reach" else "passes"
        return f"wait until {s.name} {verb} {goal}"


@dataclass(frozen=True)
class Ground:
    """One action of the planning task."""

    name: str
    action: Action | None  # None for a wait class (its seconds depend on the state)
    wait: WaitClass | None = None
    text: str = ""


def ground_actions(cd: CompiledDevice, numbers: Numbers,
                   extra_values: dict[str, list[float]] | None = None) -> list[Ground]:
    """`extra_values`: rotate values for controls whose patterns name none (`rotate(ESTOP,
    *)` on a head without a setting: see `needs_rotation_values`)."""
    sym = cd.symbols
    out: list[Ground] = []
    move_patterns = [k for k in cd.patterns.keys if k[0] == "move_to"]
    for name, c in sym.controls.items():
        probe = Action("move_to", name)
        if any(matches(k, probe, sym, cd.units) for k in move_patterns):
            out.append(Ground(pddl_name("move_to", name), probe, text=f"move_to({name})"))
        if "press" in c.actions:
            out.append(Ground(pddl_name("press", name), Action("press", name),
                              text=f"press({name})"))
        positions = c.positions or (sym.slots[c.slot].values if c.slot is not None else ())
        setters = _setters(cd, name, positions)
        if "toggle" in setters:
            for p in positions:
                out.append(Ground(pddl_name("toggle", name, p), Action("toggle", name, p),
                                  text=f"toggle({name}, {p})"))
        if "rotate" in setters:
            if positions:
                for p in positions:
                    out.append(Ground(pddl_name("rotate", name, p), Action("rotate", name, p),
                                      text=f"rotate({name}, {p})"))
            else:
                unit = c.value_unit(sym.slots)
                values = knob_values(cd, numbers, name) or (extra_values or {}).get(name, [])
                for v in values:
                    word = value_word(v, unit)
                    out.append(Ground(pddl_name("rotate", name, word),
                                      Action("rotate", name, v),
                                      text=f"rotate({name}, {fmt_number(v)}"
                                      + (f" {unit})" if unit else ")")))
    out.extend(wait_actions(cd, numbers))
    names = [g.name for g in out]
    if len(set(names)) != len(names):  # two controls whose names differ only in case/symbols
        seen: dict[str, int] = {}
        fixed = []
        for g in out:
            k = seen.get(g.name, 0)
            seen[g.name] = k + 1
            fixed.append(g if k == 0 else Ground(f"{g.name}_{k + 1}", g.action, g.wait, g.text))
        out = fixed
    return out


def _setters(cd: CompiledDevice, control: str, positions: tuple[str, ...]) -> list[str]:
    """The primitives that set a control: for a positional control that takes both toggle and
    rotate, the ones the spec's patterns name for it (a rule written for `toggle(C, ON)` does
    not see `rotate(C, ON)`, so offering the other would let a plan slip past it), else its
    kind's own: rotate if the kind turns, toggle if it only flips."""
    acts = cd.symbols.controls[control].actions
    if not positions:
        return [p for p in ("rotate",) if p in acts]
    both = [p for p in ("toggle", "rotate") if p in acts]
    if len(both) < 2:
        return both
    named = {k[0] for k in cd.patterns.keys if k[1] == "name" and k[2] == control}
    chosen = [p for p in both if p in named]
    if chosen:
        return chosen
    return ["rotate" if "rotate" in K.of(cd.symbols.controls[control].kind).actions else "toggle"]


# ------------------------------------------------------------------ knob values


def knob_values(cd: CompiledDevice, numbers: Numbers, control: str) -> list[float]:
    """One value per region the relevant thresholds cut the knob's range into (in the unit of
    the knob's setting): the thresholds themselves, the range's ends, and a value inside each
    gap that some comparison tells apart from its ends. The thresholds are those of the
    knob's setting, of the variables its action rules set from `$value`, of the comparisons
    those rules make with `$value`, the enforced limits, and the values patterns name."""
    sym = cd.symbols
    c = sym.controls[control]
    unit = c.value_unit(sym.slots)
    ops: dict[float, set[str]] = {}
    nominals: list[float] = []

    def add(v: float, which: set[str] | frozenset[str]) -> None:
        if math.isfinite(v):
            ops.setdefault(v, set()).update(which)

    def slot_points(slot: int, aff: tuple[float, float] = (1.0, 0.0)) -> None:
        """Thresholds of `slot` as knob values, where slot = a·value + b."""
        a, b = aff
        if a == 0:
            return
        info = numbers.info.get(slot)
        marks: dict[float, set[str]] = {}
        if info is not None:
            for t in info.cuts:
                marks.setdefault(t, set()).update(info.ops[t])
        for x, _ax, op, y, ay in numbers.comparisons.peers:
            for me, other, o, aff_o in ((x, y, op, ay), (y, x, FLIP[op], _ax)):
                oi = numbers.info.get(other)
                if me == slot and oi is not None and oi.finite is not None:
                    for v in oi.finite:
                        marks.setdefault(aff_o[0] * v + aff_o[1], set()).add(o)
        for lslot, lo, hi in numbers.limits:
            if lslot == slot:
                marks.setdefault(lo, set()).add(">=")
                marks.setdefault(hi, set()).add("<=")
        for pname, target in sym.param_targets.items():
            if target == slot and pname in sym.params:
                v, u = sym.params[pname]
                with contextlib.suppress(ValueError):
                    nominals.append((cd.units.convert(v, u, sym.slots[slot].unit) - b) / a)
        for t, o in marks.items():
            add((t - b) / a, o if a > 0 else {FLIP[x] for x in o})

    if c.slot is not None:
        slot_points(c.slot)
    probe = Action("rotate", control, 0.0)
    for rule in cd.actions:
        key = cd.patterns.keys[rule.pattern]
        if key[0] != "rotate" or not _target_matches(key, probe, cd):
            continue
        if key[3] == "num":
            with contextlib.suppress(ValueError):
                add(cd.units.convert(key[4][0], key[4][1], unit), {"=="})
            continue
        conds = [cd.conds[r.cond] for r in rule.requires]
        conds += [cd.conds[e.when] for e in rule.effects if e.when is not None]
        for v, o in collect(conds, set()).with_arg.get(1, {}).items():
            add(v, o)
        for e in rule.effects:
            if e.op == "=" and e.value[0] == "arg" and e.value[1] == 1:
                slot_points(e.slot, e.value[2] or (1.0, 0.0))
    if c.slot is None and c.range is None:  # a twist without a setting: the named values
        return sorted(ops)
    lo = hi = None
    if c.range is not None:
        try:
            lo, hi = (cd.units.convert(c.range[0], c.unit or unit, unit),
                      cd.units.convert(c.range[1], c.unit or unit, unit))
        except ValueError:
            lo = hi = None
    if lo is None and c.slot is not None and sym.slots[c.slot].range is not None:
        lo, hi = sym.slots[c.slot].range
    if lo is None or hi is None:
        if not ops:
            return []
        lo, hi = min(ops) - 1.0, max(ops) + 1.0
    lo, hi = min(lo, hi), max(lo, hi)
    pts = sorted({p for p in ops if lo <= p <= hi} | {lo, hi})
    out = set(pts)
    for a, b in zip(pts, pts[1:], strict=False):
        # the inside of (a, b) differs from a where a comparison flips just past a, and from
        # b where one flips at b; otherwise a or b already stands for it
        if ops.get(a, set()) & PAST_OPS or ops.get(b, set()) & AT_OPS:
            out.add(_inside(a, b, nominals))
    return sorted(out)


def needs_rotation_values(cd: CompiledDevice) -> list[str]:
    """Controls a plan can rotate whose patterns name no value and which have no setting to
    take thresholds from: their values come from the panel geometry (the IR)."""
    from macoplanner.compiler.pddl.abstraction import Comparisons

    empty = Numbers({}, Comparisons(), {})
    out = []
    for name, c in cd.symbols.controls.items():
        if "rotate" in c.actions and not c.positions and c.slot is None \
                and not knob_values(cd, empty, name):
            out.append(name)
    return out


def _target_matches(key: Any, probe: Action, cd: CompiledDevice) -> bool:
    k = (key[0], key[1], key[2], "none", None)
    return matches(k, probe, cd.symbols, cd.units)


def _inside(a: float, b: float, nominals: list[float]) -> float:
    """A readable value strictly between a and b: a nominal value, an integer, the middle."""
    for n in nominals:
        if a < n < b:
            return n
    mid = (a + b) / 2
    k = round(mid)
    if a < k < b:
        return float(k)
    for scale in (10, 100, 1000):
        k = round(mid * scale) / scale
        if a < k < b:
            return k
    return mid


# ------------------------------------------------------------------ waits


def wait_rates(view: View, s: list[Any]) -> dict[int, float]:
    """How fast each number changes per second of `wait` in state `s` (the wait rules'
    `+= $seconds` effects whose `when` holds)."""
    p = view.plan(Action("wait", seconds=0.0))
    A = (p.A[0], None, 0.0)
    rates: dict[int, float] = {}
    for slot, op, _vfn, wfn, eff in p.effects:
        t = eff.value
        if t[0] != "arg" or t[1] != 2 or op == "=":
            continue
        if wfn is not None and wfn(s, A) is not True:
            continue
        r = (t[2] or (1.0, 0.0))[0] * (1.0 if op == "+=" else -1.0)
        rates[slot] = rates.get(slot, 0.0) + r
    return {k: v for k, v in rates.items() if v != 0}


def wait_actions(cd: CompiledDevice, numbers: Numbers) -> list[Ground]:
    """The duration classes of `wait`: for each number a wait rule changes, one class per
    threshold (exactly at it / just past it, as its comparisons need), and one per variable it
    is compared with."""
    signs: dict[int, set[int]] = {}
    for rule in cd.actions:
        if cd.patterns.keys[rule.pattern][0] != "wait":
            continue
        for e in rule.effects:
            t = e.value
            if t[0] == "arg" and t[1] == 2 and e.op != "=":
                a = (t[2] or (1.0, 0.0))[0] * (1.0 if e.op == "+=" else -1.0)
                if a:
                    signs.setdefault(e.slot, set()).add(1 if a > 0 else -1)
    sym = cd.symbols
    classes: list[WaitClass] = []
    for slot in sorted(signs):
        info = numbers.info.get(slot)
        if info is None or slot in numbers.ignored:
            continue
        for cut in info.cuts:
            ops = info.ops[cut]
            modes = set()
            for sign in signs[slot]:
                at, past = (AT_OPS, PAST_OPS) if sign > 0 else (PAST_OPS, AT_OPS)
                if ops & at:
                    modes.add("reach")
                if ops & past:
                    modes.add("pass")
            for mode in ("reach", "pass"):
                if mode in modes:
                    classes.append(WaitClass(slot, mode, target=cut))
    for a, _aff_a, op, b, _aff_b in numbers.comparisons.peers:
        for x, y, o in ((a, b, op), (b, a, op)):
            if x not in signs or x in numbers.ignored or y in numbers.ignored:
                continue
            modes = {"reach"} if o in AT_OPS else set()
            if o in PAST_OPS:
                modes.add("pass")
            for mode in ("reach", "pass"):
                wc = WaitClass(x, mode, peer=y)
                if mode in modes and wc not in classes:
                    classes.append(wc)
    out = []
    for wc in classes:
        s = sym.slots[wc.slot]
        goal = (sym.slots[wc.peer].name if wc.peer is not None
                else value_word(wc.target or 0.0, s.unit))
        verb = "reaches" if wc.mode == "reach" else "passes"
        out.append(Ground(pddl_name("wait_until", s.name, verb, goal), None, wc,
                          text=wc.text(cd)))
    if not out and any(k[0] == "wait" for k in cd.patterns.keys):
        out.append(Ground("wait_1s", Action("wait", seconds=1.0), text="wait(1 s)"))
    return out


def duration(wc: WaitClass, s: list[Any], rates: dict[int, float], numbers: Numbers,
             cd: CompiledDevice) -> float | None:
    """The seconds class `wc` waits in state `s`, or None where it does not apply."""
    r = rates.get(wc.slot, 0.0)
    info = numbers.info.get(wc.slot)
    eps = info.epsilon if info else 1.0
    v = s[wc.slot]
    if wc.peer is None:
        if r == 0 or wc.target is None:
            return None
        land = wc.target if wc.mode == "reach" else wc.target + (eps if r > 0 else -eps)
        d = (land - v) / r
    else:
        aff_x, aff_y = _peer_affines(numbers, wc.slot, wc.peer)
        x = aff_x[0] * v + aff_x[1]
        y = aff_y[0] * s[wc.peer] + aff_y[1]
        rel = aff_x[0] * r - aff_y[0] * rates.get(wc.peer, 0.0)
        if rel == 0:
            return None
        if wc.mode == "pass":
            y += (eps if rel > 0 else -eps) * abs(aff_x[0])
        d = (y - x) / rel
    if not math.isfinite(d) or d <= 1e-9:
        return None
    return d


def _peer_affines(numbers: Numbers, x: int, y: int) -> tuple[tuple[float, float],
                                                              tuple[float, float]]:
    for a, aff_a, _op, b, aff_b in numbers.comparisons.peers:
        if (a, b) == (x, y):
            return aff_a, aff_b
        if (a, b) == (y, x):
            return aff_b, aff_a
    return (1.0, 0.0), (1.0, 0.0)


__all__ = ["Ground", "WaitClass", "duration", "ground_actions", "pddl_name", "wait_rates"]
