"""The resolved vocabulary of one device as plain data: slots, controls, modes, parameters.

Built once from the IR (through `compiler.symbols`, the one place that says what a name
means) and stored in the compiled model, so the check path can resolve the names of a plan,
a state document or a `verify` condition without the IR, pydantic models or pint.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

Source = tuple[str, tuple[int, int], str | None]  # manual file, (first, last) line, quote


@dataclass(frozen=True)
class SlotInfo:
    """One state variable of the symbolic state (declared, or a control's implicit state)."""

    name: str
    type: str  # "enum" | "bool" | "number"
    values: tuple[str, ...] = ()
    unit: str | None = None
    range: tuple[float, float] | None = None
    source: Source | None = None
    implicit: bool = False


@dataclass(frozen=True)
class ControlInfo:
    name: str
    kind: str
    slot: int | None = None  # the slot holding its setting (bound, implicit or shown variable)
    positions: tuple[str, ...] = ()
    unit: str | None = None
    range: tuple[float, float] | None = None
    readonly: bool = False
    lit: Any = None  # LED: the lowered `lit` condition
    lit_text: str | None = None
    shows: bool = False  # a display: the slot is the shown variable (read-only)
    actions: frozenset[str] = frozenset()  # primitives that apply to it (besides move_to)
    rot_unit: str | None = None  # unit of an angle rotated on it (not its setting's)
    rotatable: bool = False  # declares a `rotation` range: a number rotated on it is an angle
    # a positional control's pointer angle of each position (in rot_unit), the half-width of
    # a detent, and the angles it can be turned to (its rotation range, else its detents')
    angles: tuple[tuple[str, float], ...] = ()
    detent: float = 0.0
    angle_range: tuple[float, float] | None = None
    angle_source: Source | None = None

    def position_at(self, angle: float) -> str | None:
        """The position whose detent holds `angle`; None between detents (no position)."""
        for name, a in self.angles:
            if abs(angle - a) <= self.detent + 1e-9 * max(1.0, abs(a)):
                return name
        return None

    def angle_fault(self, angle: float) -> tuple[str, str] | None:
        """Why turning this positional control's pointer to `angle` is a violation: (rule,
        what is wrong), or None when the angle lands in a detent."""
        from macoplanner.compiler.semantics.values import fmt_number

        if not self.angles or self.position_at(angle) is not None:
            return None
        unit = f" {self.rot_unit}" if self.rot_unit else ""
        lo, hi = self.angle_range or (0.0, 0.0)
        eps = 1e-9 * max(1.0, abs(lo), abs(hi))
        if not lo - eps <= angle <= hi + eps:
            return (f"rotation:{self.name}", f"outside its rotation range "
                    f"({fmt_number(lo)} .. {fmt_number(hi)}{unit})")
        detents = ", ".join(f"{n} at {fmt_number(a)}" for n, a in self.angles)
        return (f"detent:{self.name}", f"between its detents ({detents}{unit}): it counts as "
                "no position")

    def value_unit(self, slots: tuple[SlotInfo, ...]) -> str | None:
        """The unit a rotate value is normalized to: a numeric setting's, else the
        rotation's (an angle turned on a control whose setting is not a number)."""
        if self.slot is not None and slots[self.slot].type == "number":
            return slots[self.slot].unit
        return self.rot_unit


@dataclass
class Symbols:
    slots: tuple[SlotInfo, ...]
    controls: dict[str, ControlInfo]
    modes: dict[str, Any] = field(default_factory=dict)  # name → lowered predicate
    mode_texts: dict[str, str] = field(default_factory=dict)
    params: dict[str, tuple[float, str | None]] = field(default_factory=dict)  # nominal
    param_targets: dict[str, int] = field(default_factory=dict)  # parameter → slot it is for
    values: frozenset[str] = frozenset()
    names: dict[str, str] = field(default_factory=dict)  # every declared name → its kind

    def __post_init__(self) -> None:
        self.slot_index = {s.name: i for i, s in enumerate(self.slots)}

    def __getstate__(self) -> dict[str, Any]:
        d = dict(self.__dict__)
        d.pop("slot_index", None)
        return d

    def __setstate__(self, d: dict[str, Any]) -> None:
        self.__dict__.update(d)
        self.slot_index = {s.name: i for i, s in enumerate(self.slots)}

    def slot_of(self, name: str) -> int | None:
        """The slot a state variable or a control with a setting reads."""
        i = self.slot_index.get(name)
        if i is not None:
            return i
        c = self.controls.get(name)
        return c.slot if c is not None else None

    def state_names(self) -> list[str]:
        return [s.name for s in self.slots]
