"""Abs(): a plan's `initial_state`, a flat state document or a device-memory document → x0.

x0 starts from the spec's defaults (implicit control states included); a flat map overrides
them by state variable or control name. A device-memory document (docs/formats.md) contributes
its `control_states` and `parameters` slots (keyed by control, state variable or parameter
name) and its `mode`. A slot becomes *unknown* — never a guess — when its reading is stale
(older than `STALE_AFTER_S` relative to `now`, per slot or for the whole document), when its
confidence is below `CONFIDENCE_FLOOR`, when `verification_status` records it as failed, or
when a flat document gives it as `null`. Everything that later depends on an unknown value
fails closed.

Observations that are not variables are used, not ignored: a recorded mode, or an LED seen lit
or dark, fixes the variables its predicate pins down (`RUNNING_WITH_LOAD` = engine == RUNNING
& load == ON) where the document says nothing else, and must agree with the state: a
disagreement makes the variables the document did not give unknown, or — if it gave all of
them — is an error in the document (E105).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.plans import (
    InputError,
    Issue,
    JsonPath,
    _guess,
    _number,
    schema_issues,
)
from macoplanner.compiler.semantics.values import UNKNOWN, fmt_number, value_text
from macoplanner.ir_schema import kinds as K

if TYPE_CHECKING:
    from macoplanner.ir_schema import model as M

STALE_AFTER_S = 5.0
CONFIDENCE_FLOOR = 0.5
MEMORY_KEYS = frozenset({"mode", "control_states", "parameters", "last_action",
                         "verification_status", "confidence", "timestamp", "now"})


@dataclass
class Abstract:
    values: list[Any]
    reasons: dict[str, str] = field(default_factory=dict)  # unknown variable → why
    explicit: set[int] = field(default_factory=set)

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

    def unknown(self, slot: int, why: str) -> None:
        self.x[slot] = UNKNOWN
        self.reasons[self.sym.slots[slot].name] = why
        self.explicit.add(slot)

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
        if value is None:
            self.unknown(slot, "given as null")
            return
        v = self.coerce(slot, value, path, name)
        if v is not None:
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
            v = self.cd.units.convert(float(value), unit or info.unit, info.unit)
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
        for what, cond, want, path in self.observed:
            v = C.eval3(cond, self.x)
            if v is None or v == want:
                continue
            loose = [i for i in C.deps(cond) if i not in self.explicit]
            if loose:
                for i in loose:
                    self.unknown(i, f"contradicts the observation that {what}")
            else:
                self.issues.append(Issue("E105", f"the document contradicts itself: {what}, "
                                         "but the values it gives say otherwise", path))

    def result(self) -> Abstract:
        if self.issues:
            raise InputError(self.issues)
        return Abstract(self.x, self.reasons, self.explicit)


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


# ------------------------------------------------------------------ entry points


def abstract(cd: CompiledDevice, initial_state: Mapping[str, Any] | None = None,
             document: Any = None, *, now: float | None = None) -> Abstract:
    """x0 from the spec's defaults, a plan's `initial_state`, then a state document (a flat
    map, `{"state": {...}}`, or a device-memory document, which takes precedence)."""
    b = _Builder(cd)
    for k, v in (initial_state or {}).items():
        b.set(k, v, ("initial_state", k))
    if document is not None:
        _apply_document(b, document, now)
    b.settle()
    return b.result()


def _apply_document(b: _Builder, doc: Any, now: float | None) -> None:
    from macoplanner.ir_schema.plan import DeviceMemory

    if isinstance(doc, DeviceMemory):
        _apply_memory(b, doc, now)
        return
    if not isinstance(doc, Mapping):
        raise InputError([Issue("E101", "a state document is a JSON object")])
    if set(doc) == {"state"} and isinstance(doc["state"], Mapping):
        for k, v in doc["state"].items():
            b.set(k, v, ("state", k))
        return
    if set(doc) & MEMORY_KEYS:
        from pydantic import ValidationError

        try:
            mem = DeviceMemory.model_validate(dict(doc))
        except ValidationError as e:
            raise InputError(schema_issues(e)) from None
        _apply_memory(b, mem, now)
        return
    for k, v in doc.items():
        if isinstance(v, dict | list):
            b.issues.append(Issue("E105", f"{k}: a state value is a string, number, boolean "
                                  "or null", (k,)))
            continue
        b.set(k, v, (k,))


def _apply_memory(b: _Builder, mem: Any, now: float | None) -> None:
    if mem.device is not None and mem.device != b.cd.name:
        raise InputError([Issue("E102", f"the device memory is for '{mem.device}', the plan "
                                f"for '{b.cd.name}'", ("device",))])
    ref = mem.now if mem.now is not None else (now if now is not None else time.time())

    def doubt(key: str, names: tuple[str, ...]) -> str | None:
        """Why a slot's reading cannot be trusted, or None."""
        status = mem.verification_status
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
            t = next((ts[n] for n in (key, *names) if n in ts), None)
        else:
            t = ts
        if t is not None and ref - t > STALE_AFTER_S:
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
                b.unknown(slot, why)
                continue
            if why is not None and sym.controls.get(key) is not None:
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
