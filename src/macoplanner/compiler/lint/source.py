"""Positions inside spec text.

The IR keeps spans of items and expressions, but many names are stored as plain strings (a
binding, an FSM's mode names, a step's target). To point a diagnostic at the name itself, we
search for it as a whole word inside its item's span, skipping strings and comments.
"""

from __future__ import annotations

import bisect
import re
from dataclasses import dataclass

from macoplanner.ir_schema.span import Span

_SKIP = r'"(?:[^"\\\n]|\\.)*"|#[^\n]*'


@dataclass(frozen=True)
class Where:
    """A diagnostic location: 1-based line and column, exclusive end column."""

    file: str
    line: int
    column: int
    end_line: int
    end_column: int

    @classmethod
    def of(cls, span: Span) -> Where:
        return cls(span.file, span.line, span.column, span.end_line, span.end_column)


class SourceText:
    """One file's text with line offsets, for span ↔ offset arithmetic."""

    def __init__(self, file: str, text: str):
        self.file = file
        self.text = text
        self.starts = [0] + [m.end() for m in re.finditer("\n", text)]

    def offset(self, line: int, column: int) -> int:
        line = min(max(line, 1), len(self.starts))
        return min(self.starts[line - 1] + max(column, 1) - 1, len(self.text))

    def position(self, offset: int) -> tuple[int, int]:
        i = bisect.bisect_right(self.starts, offset) - 1
        return i + 1, offset - self.starts[i] + 1

    def where(self, start: int, end: int) -> Where:
        line, col = self.position(start)
        end_line, end_col = self.position(end)
        return Where(self.file, line, col, end_line, end_col)

    def find(self, span: Span, word: str, *, after: str | None = None,
             nth: int = 1) -> Where | None:
        """The `nth` (1-based; -1: last) whole word `word` inside `span`, after the first
        `after` text if given, outside strings and comments; None when it is not there."""
        start = self.offset(span.line, span.column)
        end = self.offset(span.end_line, span.end_column)
        if after is not None:
            pat = re.escape(after)
            if re.fullmatch(r"\w+", after):
                pat = rf"(?<![A-Za-z0-9_]){pat}(?![A-Za-z0-9_])"
            m = self._first(pat, start, end)
            if m is None:
                return None
            start = m[1]
        hit = self._first(rf"(?<![A-Za-z0-9_$]){re.escape(word)}(?![A-Za-z0-9_])", start,
                          end, nth=nth)
        return self.where(*hit) if hit else None

    def find_regex(self, span: Span, pattern: str) -> Where | None:
        """The first match of `pattern` inside `span`, outside strings and comments."""
        start = self.offset(span.line, span.column)
        end = self.offset(span.end_line, span.end_column)
        hit = self._first(pattern, start, end)
        return self.where(*hit) if hit else None

    def _first(self, pattern: str, start: int, end: int,
               nth: int = 1) -> tuple[int, int] | None:
        found = None
        seen = 0
        for m in re.finditer(f"(?P<skip>{_SKIP})|(?:{pattern})", self.text[start:end]):
            if m.group("skip") is not None:
                continue
            found = (start + m.start(), start + m.end())
            seen += 1
            if seen == nth:
                return found
        return found if nth == -1 else None
