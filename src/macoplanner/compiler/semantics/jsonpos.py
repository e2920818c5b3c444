"""Where a value sits in a JSON text, so schema errors can point at `file:line:col`.

The standard `json` module reports positions only for syntax errors. This small scanner runs
over a text that `json.loads` already accepted and records, for every path (`("steps", 2,
"value")`), the position of the object key (for members) or of the value (for array
elements). It is used on error paths and for SARIF regions only, and to find where a key
is repeated (`json.loads` keeps the last one silently).
"""

from __future__ import annotations

import contextlib

Path = tuple[str | int, ...]
_WS = " \t\r\n"


class _Scanner:
    def __init__(self, text: str) -> None:
        self.t = text
        self.i = 0
        self.pos: dict[Path, int] = {}
        self.repeated: list[tuple[Path, int]] = []  # a key seen twice in one object

    def ws(self) -> None:
        t, n = self.t, len(self.t)
        while self.i < n and t[self.i] in _WS:
            self.i += 1

    def value(self, path: Path) -> None:
        self.ws()
        c = self.t[self.i] if self.i < len(self.t) else ""
        if c == "{":
            self.i += 1
            self.ws()
            if self.t[self.i] == "}":
                self.i += 1
                return
            while True:
                self.ws()
                start = self.i
                key = self.string()
                if (*path, key) in self.pos:
                    self.repeated.append(((*path, key), start))
                self.pos.setdefault((*path, key), start)
                self.ws()
                self.i += 1  # ':'
                self.value((*path, key))
                self.ws()
                c = self.t[self.i]
                self.i += 1
                if c == "}":
                    return
        elif c == "[":
            self.i += 1
            self.ws()
            if self.t[self.i] == "]":
                self.i += 1
                return
            k = 0
            while True:
                self.ws()
                self.pos.setdefault((*path, k), self.i)
                self.value((*path, k))
                self.ws()
                c = self.t[self.i]
                self.i += 1
                if c == "]":
                    return
                k += 1
        elif c == '"':
            self.string()
        else:
            while self.i < len(self.t) and self.t[self.i] not in ",]}" + _WS:
                self.i += 1

    def string(self) -> str:
        import json

        start = self.i
        self.i += 1
        t = self.t
        while t[self.i] != '"':
            self.i += 2 if t[self.i] == "\\" else 1
        self.i += 1
        return json.loads(t[start:self.i])


def _scan(text: str) -> _Scanner:
    s = _Scanner(text)
    s.ws()
    s.pos[()] = s.i
    # positions found so far stay usable (a text nested too deeply for the scanner included)
    with contextlib.suppress(IndexError, ValueError, RecursionError):
        s.value(())
    return s


def _line_col(text: str, off: int) -> tuple[int, int]:
    return text.count("\n", 0, off) + 1, off - (text.rfind("\n", 0, off) + 1) + 1


def positions(text: str) -> dict[Path, tuple[int, int]]:
    """Path → (line, column), 1-based; the root is at its first non-blank character."""
    return {p: _line_col(text, off) for p, off in _scan(text).pos.items()}


def repeated_keys(text: str) -> list[tuple[Path, tuple[int, int], tuple[int, int]]]:
    """Each key given twice in one object: its path, where it is repeated and where it was
    first given."""
    s = _scan(text)
    return [(p, _line_col(text, off), _line_col(text, s.pos[p])) for p, off in s.repeated]


def locate(text: str, path: Path) -> tuple[int, int]:
    """The position of `path`, or of its nearest recorded ancestor."""
    pos = positions(text)
    p = tuple(path)
    while p not in pos and p:
        p = p[:-1]
    return pos.get(p, (1, 1))


def path_text(path: Path) -> str:
    """`steps[2].value` for messages."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "the document"
