"""The symbol table of a device: what each name means, and its value domain.

One place answers "what is `LED_ON`?" for lint, the checker, the PDDL exporter and retrieval:
a state variable, a control (with its setting: bound variable, implicit position state, LED
logic or display), a mode, a parameter, a procedure, a rule... Enum values and positions live
in their own namespace.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import model as M

SymbolKind = Literal[
    "state", "control", "mode", "fsm", "procedure", "safety", "parameter", "rule", "test",
    "auto",
]


@dataclass(frozen=True)
class Domain:
    """The values a name can take in a condition."""

    type: Literal["enum", "bool", "number"]
    values: tuple[str, ...] = ()
    unit: str | None = None
    range: tuple[float, float] | None = None


BOOL = Domain("bool")
LED_DOMAIN = Domain("enum", ("OFF", "ON"))


@dataclass(frozen=True)
class Symbol:
    name: str
    kind: SymbolKind
    item: M.Item
    domain: Domain | None = None
    var: str | None = None  # the state variable this name reads (state, bound control)


@dataclass
class SymbolTable:
    device: M.Device
    symbols: dict[str, Symbol] = field(default_factory=dict)
    duplicates: list[tuple[M.Item, M.Item]] = field(default_factory=list)
    values: set[str] = field(default_factory=set)

    @classmethod
    def of(cls, device: M.Device) -> SymbolTable:
        t = cls(device)
        for s in device.states:
            t._add(Symbol(s.name, "state", s, _state_domain(s), var=s.name))
            t.values.update(s.values)
        states = {s.name: s for s in device.states}
        for c in device.controls:
            t._add(Symbol(c.name, "control", c, control_domain(c, states),
                          var=control_var(c)))
            t.values.update(c.positions)
            if K.of(c.kind).lamp:
                t.values.update(LED_DOMAIN.values)
        for kind, items in (
            ("mode", device.modes), ("fsm", device.fsms), ("procedure", device.procedures),
            ("safety", device.safety), ("rule", device.rules), ("test", device.tests),
            ("auto", device.autos),
        ):
            for i in items:
                t._add(Symbol(i.name, kind, i, BOOL if kind == "mode" else None))
        for p in device.parameters:
            t._add(Symbol(p.name, "parameter", p, Domain("number", unit=p.unit,
                                                         range=p.interval)))
        return t

    def _add(self, sym: Symbol) -> None:
        if sym.name in self.symbols:
            self.duplicates.append((self.symbols[sym.name].item, sym.item))
        else:
            self.symbols[sym.name] = sym

    def get(self, name: str) -> Symbol | None:
        return self.symbols.get(name)

    def names(self, *kinds: SymbolKind) -> list[str]:
        return [n for n, s in self.symbols.items() if not kinds or s.kind in kinds]

    def domain(self, name: str) -> Domain | None:
        s = self.symbols.get(name)
        return s.domain if s else None

    def control(self, name: str) -> M.Control | None:
        s = self.symbols.get(name)
        return s.item if s and s.kind == "control" else None  # type: ignore[return-value]


def _state_domain(s: M.StateVar) -> Domain:
    return Domain(s.type, s.values, s.unit, s.range)


def control_var(c: M.Control) -> str | None:
    """The state variable holding the control's setting: its binding, or its own implicit
    state (named after the control) for positional controls and knobs without a binding."""
    if c.bind:
        return c.bind
    if c.shows:
        return c.shows
    if c.positions or c.range is not None:
        return c.name
    return None


def control_domain(c: M.Control, states: dict[str, M.StateVar]) -> Domain | None:
    if K.of(c.kind).lamp:
        return LED_DOMAIN
    var = c.bind or c.shows
    if var and var in states:
        return _state_domain(states[var])
    if c.positions:
        return Domain("enum", c.positions)
    if c.range is not None:
        return Domain("number", unit=c.unit, range=c.range)
    return None


def implicit_states(device: M.Device) -> list[M.StateVar]:
    """State variables the controls add: one per positional control or knob without `bind`."""
    out = []
    for c in device.controls:
        if c.bind or c.shows or K.of(c.kind).lamp:
            continue
        if c.positions:
            default = c.default or c.positions[0]
            out.append(M.StateVar(name=c.name, type="enum", values=c.positions,
                                  default=X.Ref(name=default), span=c.span))
        elif c.range is not None:
            out.append(M.StateVar(name=c.name, type="number", unit=c.unit, range=c.range,
                                  default=X.Quantity(value=c.range[0], unit=c.unit),
                                  span=c.span))
    return out
