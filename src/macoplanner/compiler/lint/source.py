"""Positions inside spec text.

Names are located by the spans the parser records (`Item.spans`), never by searching the
text; the text is kept for offset arithmetic, such as cutting a caret to an item's first line.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

from macoplanner.ir_schema.span import Span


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
        self.starts = [0]
        i = text.find("\n")
        while i >= 0:
            self.starts.append(i + 1)
            i = text.find("\n", i + 1)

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
