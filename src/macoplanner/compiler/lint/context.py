"""What every check needs: the device, its symbol table, the spec texts, and a diagnostic sink."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import cast

from macoplanner.compiler.lint.source import SourceText, Where
from macoplanner.compiler.symbols import SymbolTable
from macoplanner.grammar.codes import CODES
from macoplanner.grammar.diagnostics import Diagnostic, Severity, did_you_mean
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.span import Span

# What each kind of item is called in messages.
ITEM_KIND: dict[type, str] = {
    M.StateVar: "state variable", M.Control: "control", M.ActionRule: "action rule",
    M.AutoTransition: "auto transition", M.Mode: "mode", M.Fsm: "fsm",
    M.Procedure: "procedure", M.SafetyClause: "safety clause", M.Parameter: "parameter",
    M.Relation: "relation", M.Rule: "rule", M.SpecTest: "test", M.ProcStep: "step",
    M.FsmTransition: "transition", M.Requirement: "requirement",
}

@dataclass
class Lint:
    """Lint state of one device; checks call `report` and the locating helpers."""

    device: M.Device
    sources: dict[str, SourceText]
    symbols: SymbolTable = field(init=False)
    diagnostics: list[Diagnostic] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.symbols = SymbolTable.of(self.device)

    # -- reporting
    def report(self, code: str, where: Where | Span | None, message: str,
               help: str | None = None, related: Iterable[str] = ()) -> None:
        w = self.where_of(where)
        severity = cast(Severity, CODES[code].severity if code in CODES else "error")
        end_column = max(w.end_column, w.column + 1) if w.end_line == w.line else w.end_column
        self.diagnostics.append(Diagnostic(w.file, w.line, w.column, w.end_line, end_column,
                                           severity, code, message, help, tuple(related)))

    def where_of(self, where: Where | Span | None) -> Where:
        """A concrete location; without one, the device's first line."""
        if isinstance(where, Where):
            return where
        if isinstance(where, Span):
            return Where.of(where)
        span = self.device.span
        if span is not None:
            return Where(span.file, span.line, span.column, span.line, span.column + 6)
        file = self.device.files[0] if self.device.files else "<spec>"
        return Where(file, 1, 1, 1, 2)

    # -- locating names: the parser records where each is written (`spans`)
    @staticmethod
    def at(item: M.Item | M.Manual | M.Provenance, role: str) -> Span | None:
        """Where the name in `role` of `item` is written, else the whole item."""
        return item.spans.get(role) or item.span

    def item_name(self, item: M.Item) -> Span | None:
        """The declared name of a named item, e.g. `engine` in `state engine: ...`."""
        return self.at(item, "name")

    def anchor(self, item: M.Item) -> Where | Span | None:
        """A short location for a whole item: its name, or its pattern for action rules."""
        if isinstance(item, M.ActionRule):
            return item.pattern.span or item.span
        if isinstance(item, M.ProcStep | M.FsmTransition | M.Relation | M.Requirement):
            return self.first_line(item.span)
        return self.item_name(item)

    def first_line(self, span: Span | None) -> Where | Span | None:
        if span is None or span.line == span.end_line:
            return span
        src = self.sources.get(span.file)
        if src is None:
            return span
        start = src.offset(span.line, span.column)
        end = src.text.find("\n", start)
        return src.where(start, end if end >= 0 else len(src.text))

    @staticmethod
    def suggest(word: str, candidates: Iterable[str]) -> str | None:
        guess = did_you_mean(word, candidates)
        return f"did you mean '{guess}'?" if guess and guess != word else None


def kind_of(item: object) -> str:
    return ITEM_KIND.get(type(item), type(item).__name__.lower())


def location_text(span: Span | None) -> str:
    return f"{span.file}:{span.line}:{span.column}" if span else "?"
