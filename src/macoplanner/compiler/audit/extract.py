"""The manual audit's extractor: every safety-relevant statement of a markdown manual.

A statement is what an operator who read the manual would expect the spec to keep:
- a WARNING / CAUTION / DANGER / NOTE block: one statement for the whole block;
- a row of an interlock or permitted-transition table (a header names a condition, guard,
  trigger, forbidden or permitted action, or has From and To columns): every row;
- any other table row, list item sentence or paragraph sentence that says never / do not /
  only / must / shall / forbidden / before / after / until / within / without delay /
  at least / at most, or states a numeric limit or duration (a number with a unit; in a
  table, a number under a column whose header names a unit).
Headings and fenced code are not statements. The result depends on the manual's text only,
so the same manual always gives the same list; ids hash the statement's text, so they survive
edits elsewhere in the manual. Positions are offsets into `ManualText.index()`'s normalized
text, the same text provenance quotes are found in.
"""

from __future__ import annotations

import bisect
import hashlib
import re
from dataclasses import dataclass

from macoplanner.compiler.lint.provenance import ManualText, normalize

KEYWORDS = re.compile(r"\b(?:never|do not|don't|only|must|shall|forbidden|before|after|until|"
                      r"within|without delay|at least|at most)\b", re.IGNORECASE)
UNITS = ("ms", "s", "sec", "seconds", "second", "min", "minutes", "minute", "h", "hours",
         "hour", "°C", "°F", "degC", "K", "kV", "mV", "V", "mA", "A", "kHz", "MHz", "Hz",
         "mW", "kW", "W", "%", "mbar", "bar", "kPa", "Pa", "psi", "rpm", "nm", "µm", "mm",
         "cm", "m", "N m", "Nm", "N", "degrees", "degree", "deg", "°", "mJ", "J", "kg", "g",
         "l", "L")
_UNIT = "|".join(re.escape(u) for u in sorted(UNITS, key=len, reverse=True))
QUANTITY = re.compile(r"(?<![\w.])\d+(?:\.\d+)?(?:\s*(?:±|\+/-)\s*\d+(?:\.\d+)?)?\s*"
                      rf"(?:{_UNIT})(?![\w°])")
_NUMBER = re.compile(r"(?<![\w.-])\d+(?:\.\d+)?(?![\w-])")
_ADMONITION = re.compile(r"^(?:>\s*)?\*\*(WARNING|CAUTION|DANGER|NOTE)\b[^*]*\*\*")
_ITEM = re.compile(r"^\s*(?:[-*+]|\d+[.)])\s+")
_SENTENCE_END = re.compile(r"(?<!\be\.g\.)(?<!\bi\.e\.)(?<!\bNo\.)(?<=[.!?])\s+"
                           r"(?=[A-Z0-9`(\"*])")
_RULE_HEADERS = ("forbidden", "permitted", "interlock", "condition", "guard", "trigger")


@dataclass(frozen=True)
class Statement:
    """One extracted statement: its kind, lines, offsets in the normalized manual, and text."""

    id: str
    kind: str  # warning, caution, danger, note, interlock, transition, rule, limit
    first: int
    last: int
    start: int
    end: int
    text: str
    column: int
    end_column: int


def extract(manual: ManualText) -> list[Statement]:
    """Every safety-relevant statement of the manual, in the order of the text."""
    found: list[tuple[str, int, int, int, int]] = []  # kind, first, last, start, end
    lines, flat_starts = manual.lines, manual.index()[1]
    i, fenced = 0, False
    while i < len(lines):
        s = lines[i].strip()
        if s.startswith("```"):
            fenced, i = not fenced, i + 1
        elif fenced or not s or s.startswith("#"):
            i += 1
        elif s.startswith("|"):
            j = i
            while j < len(lines) and lines[j].strip().startswith("|"):
                j += 1
            found += _table(lines, flat_starts, i, j)
            i = j
        else:
            j = i + 1
            while j < len(lines) and _continues(lines[j]):
                j += 1
            found += _block(manual, i, j)
            i = j
    return _statements(manual, found)


def _continues(line: str) -> bool:
    s = line.strip()
    return bool(s) and not s.startswith(("#", "|", "```")) and not _ITEM.match(line) \
        and not _ADMONITION.match(s)


def _block(manual: ManualText, i: int, j: int) -> list[tuple[str, int, int, int, int]]:
    """A paragraph or list item (lines i..j-1, 0-based): one admonition, or its sentences."""
    flat, starts = manual.index()
    start = starts[i]
    text = " ".join(normalize(x) for x in manual.lines[i:j])
    m = _ADMONITION.match(text)
    if m:
        return [(m.group(1).lower(), i + 1, j, start, start + len(text))]
    out = []
    pos = 0
    for piece in [*_SENTENCE_END.split(text)]:
        at = text.index(piece, pos)
        pos = at + len(piece)
        kind = "rule" if KEYWORDS.search(piece) else "limit" if QUANTITY.search(piece) else None
        if kind is not None:
            a, b = start + at, start + pos
            out.append((kind, bisect.bisect_right(starts, a), bisect.bisect_right(starts, b - 1),
                        a, b))
    return out


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _table(lines: list[str], starts: list[int], i: int,
           j: int) -> list[tuple[str, int, int, int, int]]:
    """Rows of the table at lines i..j-1 (0-based): header, separator, data rows."""
    header = [c.lower() for c in _cells(lines[i])]
    if {"from", "to"} <= set(header):
        table_kind: str | None = "transition"
    elif any(w in c for c in header for w in _RULE_HEADERS):
        table_kind = "interlock"
    else:
        table_kind = None
    unit_of_row = next((k for k, c in enumerate(header) if c == "unit"), None)
    in_unit = {k for k, c in enumerate(header)  # "Size (mm)": the column's numbers have a unit
               if any(t in UNITS for t in re.findall(r"[^\s(),/]+", c))}
    out = []
    for k in range(i + 1, j):
        cells = _cells(lines[k])
        if all(set(c) <= set("-: ") for c in cells):
            continue  # the separator row
        row = normalize(lines[k])
        has_unit = unit_of_row is not None and unit_of_row < len(cells) \
            and cells[unit_of_row].strip("- ") != ""
        numeric = QUANTITY.search(row) or any(
            _NUMBER.search(c) for n, c in enumerate(cells)
            if n in in_unit or (has_unit and n != unit_of_row))
        kind = table_kind or ("rule" if KEYWORDS.search(row) else "limit" if numeric else None)
        if kind is not None:
            out.append((kind, k + 1, k + 1, starts[k], starts[k] + len(row)))
    return out


def _statements(manual: ManualText, found: list[tuple[str, int, int, int, int]]
                ) -> list[Statement]:
    flat, starts = manual.index()
    seen: dict[str, int] = {}
    out = []
    for kind, first, last, a, b in found:
        text = flat[a:b]
        digest = hashlib.sha1(text.encode("utf-8")).hexdigest()[:8]
        seen[digest] = seen.get(digest, 0) + 1
        sid = digest if seen[digest] == 1 else f"{digest}-{seen[digest]}"
        out.append(Statement(sid, kind, first, last, a, b, text,
                             _column(manual, first, a - starts[first - 1]),
                             _column(manual, last, b - starts[last - 1])))
    return out


def _column(manual: ManualText, line: int, offset: int) -> int:
    """The 1-based column of a normalized offset in the raw line (indentation put back)."""
    raw = manual.lines[line - 1]
    return min(len(raw) - len(raw.lstrip()) + offset, len(raw)) + 1


def span_of(manual: ManualText, lines: tuple[int, int], quote: str | None) -> tuple[int, int]:
    """The part of the normalized manual a citation covers: its quote where the quote is in
    the cited lines, else the whole cited lines (empty for lines outside the manual)."""
    first, last = lines
    if not 1 <= first <= last <= len(manual.lines):
        return (0, 0)
    flat, starts = manual.index()
    a = starts[first - 1]
    b = starts[last - 1] + len(normalize(manual.lines[last - 1]))
    if quote:
        q = normalize(quote)
        at = flat.find(q, a, b) if q else -1
        if at >= 0:
            return (at, at + len(q))
    return (a, b)


_MARKUP = re.compile(r"^(?:[|>\s]+|[-*+]\s+|\d+[.)]\s+)?(?:\*\*[A-Z]+:?\*\*:?\s*)?")


def suggested_quote(text: str, limit: int = 60) -> str:
    """The statement's opening words after its markup (a table's `|`, a list marker, a
    `**WARNING:**`), up to `limit` characters: a quote that is on the statement's lines."""
    text = text[_MARKUP.match(text).end():].rstrip(" |") or text  # type: ignore[union-attr]
    if len(text) <= limit:
        return text
    cut = text.rfind(" ", 0, limit)
    return text[:cut if cut > 0 else limit]
