"""The control kinds: one row per kind the spec language accepts, one column per distinction
that lint, the lowering, the verifiers and the planner make between kinds.

Every module asks this table (`K.of(c.kind).lamp`) instead of testing kind names, so a new
kind is one row here (and its name in docs/spec-language.md). A name that is not in the table
is no kind: lint reports it (E010) and `of` gives `NO_KIND`, which accepts no primitive,
has no setting and declares nothing, so a spec that skipped lint still fails closed.
Plain data on purpose: `check` imports it on every cold start.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

Operation = Literal["press", "toggle", "rotate"]
# The primitives that operate a control; move_to reaches every control, verify and wait none.
OPERATIONS: tuple[Operation, ...] = ("press", "toggle", "rotate")


@dataclass(frozen=True)
class ControlKind:
    """What a control of this kind accepts, holds and must declare."""

    name: str
    noun: str  # in messages: "the LED X", "a key switch"
    plural: str  # in messages: "only LEDs have ..."
    # The primitives that operate it. A control with a rotation range also takes rotate,
    # unless its kind is passive.
    actions: frozenset[Operation]
    # What the robot sets it to, and so what `bind` must name: named positions (an enum; it
    # must declare them or bind one), a number (it must declare a range or bind one), or
    # nothing (a bind is an error).
    setting: Literal["positions", "number"] | None
    ranged: bool  # may declare a numeric range `[l, r] unit`
    # Reads ON/OFF, lit exactly when its `lit when` condition holds: it must declare one, and
    # no other kind may.
    lamp: bool
    # `shows VAR`: the variable it reads out ("required": must say which; "allowed": may).
    shows: Literal["required", "allowed"] | None
    # Turned to one of many values (a dial): an instruction naming it asks retrieval for the
    # allowed range, unit and tolerance even without a declared range.
    dial: bool
    # An emergency stop: operating it is for emergencies (fuzz inserts its steps anywhere).
    emergency: bool = False

    @property
    def passive(self) -> bool:
        """The robot cannot operate it (it only reports): no primitive, not even rotate on a
        rotation range; verify reads it."""
        return not self.actions


def _row(name: str, noun: str, plural: str, actions: tuple[Operation, ...] = (), *,
         setting: Literal["positions", "number"] | None = None, ranged: bool = False,
         lamp: bool = False, shows: Literal["required", "allowed"] | None = None,
         dial: bool = False, emergency: bool = False) -> ControlKind:
    return ControlKind(name, noun, plural, frozenset(actions), setting, ranged, lamp, shows, dial,
                       emergency)


_ROWS = (
    _row("button", "button", "buttons", ("press",)),
    _row("switch", "switch", "switches", ("toggle",), setting="positions"),
    _row("selector", "selector", "selectors", ("toggle", "rotate"), setting="positions",
         dial=True),
    _row("keyswitch", "key switch", "key switches", ("press", "toggle", "rotate"),
         setting="positions"),
    _row("knob", "knob", "knobs", ("rotate",), setting="number", ranged=True, dial=True),
    _row("led", "LED", "LEDs", lamp=True),
    _row("estop", "e-stop", "e-stops", ("press",), emergency=True),
    _row("display", "display", "displays", ranged=True, shows="required"),
    _row("sensor", "sensor", "sensors", ranged=True, shows="allowed"),
)
# Spec order: lint lists the kinds in this order.
KINDS: Mapping[str, ControlKind] = MappingProxyType({k.name: k for k in _ROWS})
NO_KIND = _row("", "control", "controls")


def of(name: str) -> ControlKind:
    """The row of kind `name`; `NO_KIND` (accepts and declares nothing) for an unknown one."""
    return KINDS.get(name, NO_KIND)


def plurals(has: Callable[[ControlKind], bool]) -> str:
    """The kinds with a property, for messages: "switches, selectors and key switches"."""
    names = [k.plural for k in KINDS.values() if has(k)]
    return ", ".join(names[:-1]) + " and " + names[-1] if len(names) > 1 else "".join(names)


__all__ = ["KINDS", "NO_KIND", "OPERATIONS", "ControlKind", "Operation", "of", "plurals"]
