"""Violations as the checks find them, before they become report documents.

Kept as light slotted records (no pydantic) because the verifier runs thousands of plans per
second; `verify.to_report` turns them into `ir_schema.plan.Violation`s. Each rule reports
once, at its earliest step (docs/checker.md): the checks walk the plan forward, so the first
finding of a (kind, rule) pair is the earliest and later ones are dropped.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from macoplanner.compiler.semantics.symtab import Source, Symbols
from macoplanner.compiler.semantics.values import UNKNOWN, value_text

KIND_ORDER = {"precondition": 0, "safety": 1, "parameter": 2, "verify": 3, "fsm": 4, "ltl": 5}


@dataclass(slots=True)
class Finding:
    kind: str
    rule: str
    step: int
    message: str
    state: list[Any]  # the pre-action state (the state at the violating trace position)
    formula: str | None
    source: Source | None
    unknown: tuple[str, ...] = ()  # names of the unknown values the verdict depends on

    def sort_key(self) -> tuple[int, int, str]:
        return (self.step, KIND_ORDER[self.kind], self.rule)


class Findings:
    def __init__(self) -> None:
        self.items: list[Finding] = []
        self._seen: set[tuple[str, str]] = set()

    def add(self, f: Finding) -> None:
        key = (f.kind, f.rule)
        if key not in self._seen:
            self._seen.add(key)
            self.items.append(f)

    def add_always(self, f: Finding) -> None:
        """Add even if the rule already reported at this step: several requirements of one
        action rule can fail together, and each says what it needs."""
        key = (f.kind, f.rule)
        if key in self._seen and not any(x.kind == f.kind and x.rule == f.rule
                                         and x.step == f.step for x in self.items):
            return
        self._seen.add(key)
        self.items.append(f)

    def has(self, kind: str, rule: str) -> bool:
        return (kind, rule) in self._seen

    def sorted(self) -> list[Finding]:
        return sorted(self.items, key=Finding.sort_key)


def assignments(sym: Symbols, s: list[Any], slots: Iterable[int]) -> str:
    """`load == ON, engine == RUNNING` for the given slots, in declaration order."""
    parts = []
    for i in sorted(set(slots)):
        info = sym.slots[i]
        parts.append(f"{info.name} == {value_text(s[i], info.unit)}")
    return ", ".join(parts)


def unknown_names(sym: Symbols, s: list[Any], slots: Iterable[int]) -> tuple[str, ...]:
    return tuple(sym.slots[i].name for i in sorted(set(slots)) if s[i] is UNKNOWN)


def unknown_clause(names: tuple[str, ...], reasons: dict[str, str]) -> str:
    """`load is unknown (stale: 7.2 s old)` for a message."""
    parts = [f"{n} ({reasons[n]})" if n in reasons else n for n in names]
    verb = "is" if len(names) == 1 else "are"
    return f"{', '.join(parts)} {verb} unknown"
