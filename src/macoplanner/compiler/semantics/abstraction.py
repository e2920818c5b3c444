"""Abs(): a plan's `initial_state`, a flat state document or a device-memory document → x0.

x0 starts from the spec's defaults (implicit control states included); a flat map overrides
them by state variable or control name. A device-memory document (docs/formats.md) says so
with `"format": "device-memory"` — it is never guessed from other key names, so a flat state
with a variable called `mode` or `now` is read as that variable. It contributes its
`control_states` and `parameters` slots (keyed by control, state variable or parameter name)
and its `mode`. A slot becomes *unknown* — never a guess — when its reading is stale (older
than `STALE_AFTER_S` relative to `now`, per slot or for the whole document), when its
confidence is below `CONFIDENCE_FLOOR`, when `verification_status` records it as failed, or
when a flat document gives it as `null`. Staleness never depends on the machine's clock: a
memory with timestamps needs its own `now` or the caller's. Two keys of one document that
stand for the same variable (`LOAD_SWITCH` and `load`) must agree. Everything that later
depends on an unknown value fails closed.

Observations that are not variables are used, not ignored: a recorded mode, or an LED seen lit
or dark, fixes the variables its predicate pins down (`RUNNING_WITH_LOAD` = engine == RUNNING
& load == ON) where the document says nothing else, and must agree with the state: a
disagreement makes the variables the document did not give unknown, or — if it gave all of
them, or the values given refute it on their own — is an error in the document (E105)
naming the observation and the keys it contradicts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.jsonpos import path_text
from macoplanner.compiler.semantics.plans import (
    InputError,
    Issue,
    JsonPath,
    _guess,
    _number,
    finite,
    schema_issues,
)
from macoplanner.compiler.semantics.values import UNKNOWN, fmt_number, value_text
from macoplanner.ir_schema import kinds as K

if TYPE_CHECKING:
    from macoplanner.ir_schema import model as M

STALE_AFTER_S = 5.0
CONFIDENCE_FLOOR = 0.5
MEMORY_FORMAT = "device-memory"  # the value of a device memory's required `format` key


@dataclass
class Abstract:
    values: list[Any]
    reasons: dict[str, str] = field(default_factory=dict)  # unknown variable → why
    explicit: set[int] = field(default_factory=set)
    fixed: set[int] = field(default_factory=set)  # pinned by an observation, not given

    @property
    def has_unknown(self) -> bool:
        return UNKNOWN in self.values


class _Builder:
    def __init__(self, cd: CompiledDevice) -> None:
        self.cd = cd
        self.sym = cd.symbols
        self.x = list(cd.defaults)
        # A fact declared `= unknown` stays unknown until the state gives it.
        self.reasons: dict[str, str] = {
            n: f"no default: confirm {n} in the state"
            for n, v in zip((s.name for s in self.sym.slots), self.x, strict=True)
            if v is UNKNOWN}
        self.explicit: set[int] = set()
        self.observed: list[tuple[str, C.LCond, bool, JsonPath]] = []  # (what, cond, want)
        self.issues: list[Issue] = []
        self.fixed: set[int] = set()
        self.given_at: dict[int, JsonPath] = {}  # slot → the key that gave it, last source
        self.scope: dict[int, tuple[JsonPath, Any]] = {}  # slot → (key, value): this source
        self.doubted: set[int] = set()  # made unknown by a doubted reading of this source

    def source(self) -> None:
        """A new source begins (the plan's `initial_state`, then the document): it may
        override what an earlier one gave, but its own keys must agree with each other."""
        self.scope = {}
        self.doubted = set()

    def unknown(self, slot: int, why: str) -> None:
        self.x[slot] = UNKNOWN
        self.reasons[self.sym.slots[slot].name] = why
        self.explicit.add(slot)

    def doubt(self, slot: int, why: str) -> None:
        """A reading that cannot be trusted: the variable is unknown, whatever another key of
        the same document says about it (in any order)."""
        self.unknown(slot, why)
        self.doubted.add(slot)

    def set(self, name: str, value: Any, path: JsonPath, *, parameter_ok: bool = False) -> None:
        sym = self.sym
        c = sym.controls.get(name)
        if c is not None and K.of(c.kind).lamp:
            want = _led_value(value)
            if want is None:
                if value is None:
                    return
                self.issues.append(Issue("E105", f"{name} is an LED: give ON or OFF, not "
                                         f"{_show(value)}", path))
                return
            self.observed.append((f"{name} is {'ON' if want else 'OFF'}", c.lit, want, path))
            return
        slot = sym.slot_of(name)
        if slot is None and parameter_ok:
            slot = sym.param_targets.get(name)
        if slot is None:
            pool = [*sym.slot_index, *sym.controls] + (list(sym.param_targets)
                                                        if parameter_ok else [])
            self.issues.append(Issue("E104", f"unknown state variable or control '{name}'",
                                     path, _guess(name, pool)))
            return
        v = None if value is None else self.coerce(slot, value, path, name)
        if v is None and value is not None:
            return
        if slot in self.scope:
            first, was = self.scope[slot]
            if was != v:
                self.issues.append(Issue(
                    "E105", f"{path_text(first)} and {path_text(path)} both give "
                    f"{sym.slots[slot].name}, with different values ({_shown(was)} and "
                    f"{_shown(v)})", path, "give the variable once, or the same value"))
            return
        self.scope[slot] = (path, v)
        if slot in self.doubted:
            return
        self.given_at[slot] = path
        if v is None:
            self.unknown(slot, "given as null")
            return
        self.x[slot] = v
        self.explicit.add(slot)
        self.reasons.pop(sym.slots[slot].name, None)

    def coerce(self, slot: int, value: Any, path: JsonPath, name: str) -> Any:
        info = self.sym.slots[slot]
        if info.type == "enum":
            if isinstance(value, str) and value in info.values:
                return value
            self.issues.append(Issue("E105", f"{_show(value)} is not a value of {name} "
                                     f"(values: {', '.join(info.values)})", path,
                                     _guess(str(value), info.values)))
            return None
        if info.type == "bool":
            if isinstance(value, bool):
                return value
            self.issues.append(Issue("E105", f"{name} is a boolean: give true or false, not "
                                     f"{_show(value)}", path))
            return None
        unit = None
        if isinstance(value, bool) or not isinstance(value, int | float):
            number = _number(value)
            if number is None:
                self.issues.append(Issue("E105", f"{name} is a number"
                                         f"{' in ' + info.unit if info.unit else ''}: not "
                                         f"{_show(value)}", path))
                return None
            value, unit = number
        try:
            v = finite(self.cd.units.convert(float(value), unit or info.unit, info.unit))
        except ValueError as e:
            self.issues.append(Issue("E105", f"{name}: {e}", path))
            return None
        if info.range is not None and not info.range[0] <= v <= info.range[1]:
            self.issues.append(Issue("E105", f"{name} = {value_text(v, info.unit)} is outside "
                                     f"its range [{value_text(info.range[0])}, "
                                     f"{value_text(info.range[1])}]", path))
            return None
        return v

    # -- observations
    def settle(self) -> None:
        """Let recorded modes and LEDs fix the variables nobody gave, then check them."""
        for _what, cond, want, _path in self.observed:
            for slot, v in forced(cond, want):
                if slot not in self.explicit:
                    self.x[slot] = v
                    self.fixed.add(slot)
        given_only = [v if i in self.explicit else UNKNOWN for i, v in enumerate(self.x)]
        for what, cond, want, path in self.observed:
            v = C.eval3(cond, self.x)
            if v is None or v == want:
                continue
            deps = sorted(C.deps(cond))
            if C.eval3(cond, given_only) is None:
                for i in (i for i in deps if i not in self.explicit):
                    self.unknown(i, f"contradicts the observation that {what}")
                    self.fixed.discard(i)
                continue
            slots = self.sym.slots
            by = ", ".join(f"{slots[i].name} = {value_text(self.x[i], slots[i].unit)} ("
                           f"{path_text(self.given_at[i])})" for i in deps
                           if i in self.given_at and self.x[i] is not UNKNOWN)
            self.issues.append(Issue("E105", f"the document contradicts itself: {what}, but "
                                     f"{by or 'the values it gives'} say otherwise", path))

    def result(self) -> Abstract:
        if self.issues:
            raise InputError(self.issues)
        return Abstract(self.x, self.reasons, self.explicit, self.fixed)


def forced(c: C.LCond, holds: bool = True) -> list[tuple[int, Any]]:
    """Assignments that `c` having truth value `holds` pins down: the equalities (and bare
    booleans) of what is then a conjunction — `a & b` holding, `a | b` failing, `!a` either
    way through `a`; `x != A` failing pins x == A as `x == A` holding does."""
    tag = c[0]
    if tag == "not":
        return forced(c[1], not holds)
    if (tag == "and" and holds) or (tag == "or" and not holds):
        return [a for x in c[1] for a in forced(x, holds)]
    if tag == "truth":
        return [(c[1], holds)]
    if (tag == "cmp" and c[1] in ("==", "!=") and (c[1] == "==") == holds
            and c[2][0] == "slot" and c[3][0] == "const" and c[2][2] in (None, (1.0, 0.0))):
        return [(c[2][1], c[3][1])]
    return []


def _led_value(v: Any) -> bool | None:
    if isinstance(v, bool):
        return v
    if v in ("ON", "OFF"):
        return v == "ON"
    return None


def _show(v: Any) -> str:
    import json

    return f"'{v}'" if isinstance(v, str) else json.dumps(v)


def _shown(v: Any) -> str:
    """A coerced value (None: given as null) for messages."""
    return "null" if v is None else _show(v) if isinstance(v, str | bool) else value_text(v)


# ------------------------------------------------------------------ entry points


def abstract(cd: CompiledDevice, initial_state: Mapping[str, Any] | None = None,
             document: Any = None, *, now: float | None = None) -> Abstract:
    """x0 from the spec's defaults, a plan's `initial_state`, then a state document (a flat
    map, `{"state": {...}}`, or a device memory, which takes precedence). `now` is the
    reference time of a device memory that gives none itself."""
    b = _Builder(cd)
    for k, v in (initial_state or {}).items():
        b.set(k, v, ("initial_state", k))
    if document is not None:
        b.source()
        _apply_document(b, document, now)
    b.settle()
    return b.result()


def document_kind(doc: Any) -> str:
    """`memory` (it has a `format` key), `wrapped` (`{"state": {...}}`) or `flat`: decided by
    these two keys alone, never by guessing from the names of the others."""
    from macoplanner.ir_schema.plan import DeviceMemory

    if isinstance(doc, DeviceMemory) or (isinstance(doc, Mapping) and "format" in doc):
        return "memory"
    if isinstance(doc, Mapping) and set(doc) == {"state"} and isinstance(doc["state"], Mapping):
        return "wrapped"
    return "flat"


def _apply_document(b: _Builder, doc: Any, now: float | None) -> None:
    from macoplanner.ir_schema.plan import DeviceMemory

    kind = document_kind(doc)
    if kind == "memory":
        if not isinstance(doc, DeviceMemory):
            from pydantic import ValidationError

            try:
                doc = DeviceMemory.model_validate(dict(doc))
            except ValidationError as e:
                raise InputError(schema_issues(e)) from None
        _apply_memory(b, doc, now)
        return
    if not isinstance(doc, Mapping):
        raise InputError([Issue("E101", "a state document is a JSON object")])
    items, prefix = (doc["state"], ("state",)) if kind == "wrapped" else (doc, ())
    for k, v in items.items():
        if isinstance(v, dict | list):
            b.issues.append(Issue("E105", f"{k}: a state value is a string, number, boolean "
                                  "or null", (*prefix, k)))
            continue
        b.set(k, v, (*prefix, k))


def _reference_time(b: _Builder, mem: Any, now: float | None) -> float | None:
    """The time readings are judged against: the memory's `now`, else the caller's; required
    when there are timestamps (the machine's clock would make a check unrepeatable)."""
    if mem.now is not None and now is not None and mem.now != now:
        b.issues.append(Issue("E105", f"now is {mem.now:g} here, but {now:g} was given "
                              "(--now)", ("now",), "give the reference time once"))
    ref = mem.now if mem.now is not None else now
    if ref is None and mem.timestamp is not None:
        b.issues.append(Issue("E101", "a device memory with timestamps needs the reference "
                              "time: a key 'now', or --now SECONDS", ("timestamp",)))
    if ref is not None and not math.isfinite(ref):
        b.issues.append(Issue("E101", "now is not a finite number", ()))
        return None
    return ref


def _apply_memory(b: _Builder, mem: Any, now: float | None) -> None:
    if mem.device is not None and mem.device != b.cd.name:
        raise InputError([Issue("E102", f"the device memory is for '{mem.device}', the plan "
                                f"for '{b.cd.name}'", ("device",))])
    ref = _reference_time(b, mem, now)
    reported: set[JsonPath] = set()

    def doubt(key: str, names: tuple[str, ...]) -> str | None:
        """Why a slot's reading cannot be trusted, or None."""
        status = mem.verification_status
        if status == "failed":
            return "its verification failed (verification_status: failed)"
        if isinstance(status, dict):
            for n in (key, *names):
                if status.get(n) is False:
                    return "its verification failed"
        conf = mem.confidence
        if isinstance(conf, dict):
            c = next((conf[n] for n in (key, *names) if n in conf), None)
        else:
            c = conf
        if c is not None and c < CONFIDENCE_FLOOR:
            return f"confidence {c:g} is below {CONFIDENCE_FLOOR:g}"
        ts = mem.timestamp
        if isinstance(ts, dict):
            n = next((n for n in (key, *names) if n in ts), None)
            t, tpath = (ts[n], ("timestamp", n)) if n is not None else (None, ())
        else:
            t, tpath = ts, ("timestamp",)
        if t is None or ref is None:
            return None
        if t > ref:
            if tpath not in reported:
                reported.add(tpath)
                b.issues.append(Issue("E105", f"the reading is timestamped {t:g}, after now "
                                      f"({ref:g})", tpath, "timestamps and now are seconds "
                                      "on the same clock"))
            return "its timestamp is after now"
        if ref - t > STALE_AFTER_S:
            return f"stale: the reading is {ref - t:.1f} s old"
        return None

    sym = b.sym
    for section, entries in (("control_states", mem.control_states),
                             ("parameters", mem.parameters)):
        for key, value in entries.items():
            path = (section, key)
            slot = sym.slot_of(key)
            if slot is None and section == "parameters":
                slot = sym.param_targets.get(key)
            names = (sym.slots[slot].name,) if slot is not None else ()
            why = doubt(key, names)
            if why is not None and slot is not None:
                b.doubt(slot, why)
            if why is not None and sym.controls.get(key) is not None and slot is None:
                continue  # an untrusted LED reading: nothing to use or to check
            b.set(key, value, path, parameter_ok=section == "parameters")
    if mem.mode is not None:
        if mem.mode not in sym.modes:
            b.issues.append(Issue("E104", f"'{mem.mode}' is not a mode of {b.cd.name}",
                                  ("mode",), _guess(mem.mode, sym.modes)))
        elif doubt("mode", ()) is None:
            b.observed.append((f"the mode is {mem.mode}", sym.modes[mem.mode], True, ("mode",)))


def given_document(test: M.SpecTest) -> dict[str, Any]:
    """A test's `given` as an initial-state document (what Abs() reads)."""
    from macoplanner.ir_schema import expr as X

    out: dict[str, Any] = {}
    for k, v in test.given.items():
        if isinstance(v, X.Ref):
            out[k] = v.name
        elif isinstance(v, X.BoolLit):
            out[k] = v.value
        else:
            out[k] = fmt_number(v.value) + (f" {v.unit}" if v.unit else "")
    return out
