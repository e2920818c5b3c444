"""Source positions. Kept on every IR item so diagnostics point at the spec text."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class Span(BaseModel):
    """A 1-based, end-inclusive-line / end-exclusive-column region of a file."""

    model_config = ConfigDict(frozen=True, extra="forbid")
    file: str
    line: int
    column: int
    end_line: int
    end_column: int
