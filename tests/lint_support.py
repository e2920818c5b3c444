"""Helpers shared by the lint tests: the `# ^ CODE` caret marks of the fixture specs."""

from __future__ import annotations

import re
from pathlib import Path

CARET = re.compile(r"^(\s*#\s*)(\^)\s*([EW]\d{3})\s*$")


def expectations(path: Path) -> set[tuple[str, int, int]]:
    """(code, line, column) from `# ^ CODE` lines under the line they point into."""
    out = set()
    target = 0
    for i, line in enumerate(path.read_text().splitlines(), 1):
        m = CARET.match(line)
        if m:
            out.add((m.group(3), target, len(m.group(1)) + 1))
        else:
            target = i
    return out
