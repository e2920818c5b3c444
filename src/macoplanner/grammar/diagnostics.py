"""Diagnostics: one record for parse errors, lint findings and plan errors, three renderings.

Human form (DESIGN.md §5): `file:line:col: error[E0xx]: message`, the source line, a caret
under the span and a `help:` line. JSON is a list of records; SARIF 2.1.0 is what GitHub code
scanning accepts. Lines and columns are 1-based; `end_column` is exclusive.
"""

from __future__ import annotations

import difflib
import json
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Literal

Severity = Literal["error", "warning", "note"]
SEVERITY_RANK = {"note": 0, "warning": 1, "error": 2}


@dataclass(frozen=True, order=True)
class Diagnostic:
    file: str
    line: int
    column: int
    end_line: int
    end_column: int
    severity: Severity
    code: str
    message: str
    help: str | None = None
    related: tuple[str, ...] = field(default=(), compare=False)

    def to_json(self) -> dict[str, object]:
        d = asdict(self)
        d["related"] = list(self.related)
        return d


class SpecError(Exception):
    """Input that cannot be used (exit 2), carrying its diagnostics."""

    def __init__(self, diagnostics: Sequence[Diagnostic]):
        self.diagnostics = list(diagnostics)
        super().__init__("; ".join(d.message for d in self.diagnostics))


def did_you_mean(word: str, candidates: Iterable[str]) -> str | None:
    """The closest declared name, for `help: did you mean ...?`."""
    pool = list(dict.fromkeys(candidates))
    best = difflib.get_close_matches(word, pool, n=1, cutoff=0.6)
    if not best:
        lowered = {c.lower(): c for c in pool}
        best = difflib.get_close_matches(word.lower(), list(lowered), n=1, cutoff=0.6)
        best = [lowered[b] for b in best]
    return best[0] if best else None


def sort_key(d: Diagnostic) -> tuple[str, int, int, str]:
    return (d.file, d.line, d.column, d.code)


# ------------------------------------------------------------------ renderings


def render_human(diags: Sequence[Diagnostic], sources: dict[str, str] | None = None) -> str:
    """Compiler-style text; `sources` maps a file to its text (read from disk if missing)."""
    out: list[str] = []
    cache = dict(sources or {})
    for d in diags:
        out.append(f"{d.file}:{d.line}:{d.column}: {d.severity}[{d.code}]: {d.message}")
        text = cache.get(d.file)
        if text is None:
            try:
                with open(d.file, encoding="utf-8") as fh:
                    text = fh.read()
            except (OSError, UnicodeDecodeError):
                text = ""
            cache[d.file] = text
        lines = text.splitlines()
        if 1 <= d.line <= len(lines):
            src = lines[d.line - 1].expandtabs(1)
            width = d.end_column - d.column if d.end_line == d.line else len(src) - d.column + 1
            out.append(f"{d.line:>5} | {src}")
            out.append("      | " + " " * (d.column - 1) + "^" * max(1, width))
        if d.help:
            out.append(f"      = help: {d.help}")
        out.extend(f"      = note: {r}" for r in d.related)
    return "\n".join(out)


def render_json(diags: Sequence[Diagnostic]) -> str:
    return json.dumps([d.to_json() for d in diags], indent=2)


def render_sarif(diags: Sequence[Diagnostic], tool: str = "macoplanner") -> str:
    from macoplanner.grammar.codes import CODES

    used = sorted({d.code for d in diags})
    rules = [
        {
            "id": code,
            "name": CODES[code].name if code in CODES else code,
            "shortDescription": {"text": CODES[code].summary if code in CODES else code},
            "fullDescription": {"text": CODES[code].explanation if code in CODES else code},
            "defaultConfiguration": {
                "level": _sarif_level(CODES[code].severity if code in CODES else "error")
            },
        }
        for code in used
    ]
    index = {code: i for i, code in enumerate(used)}
    results = []
    for d in diags:
        message = d.message + (f" (help: {d.help})" if d.help else "")
        results.append({
            "ruleId": d.code,
            "ruleIndex": index[d.code],
            "level": _sarif_level(d.severity),
            "message": {"text": message},
            "locations": [{
                "physicalLocation": {
                    "artifactLocation": {"uri": d.file.replace("\\", "/")},
                    "region": {
                        "startLine": d.line,
                        "startColumn": d.column,
                        "endLine": d.end_line,
                        "endColumn": max(d.end_column, d.column + 1)
                        if d.end_line == d.line else d.end_column,
                    },
                }
            }],
        })
    from macoplanner import __version__

    doc = {
        "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
        "version": "2.1.0",
        "runs": [{
            "tool": {"driver": {
                "name": tool,
                "version": __version__,
                "rules": rules,
            }},
            "results": results,
        }],
    }
    return json.dumps(doc, indent=2)


def _sarif_level(severity: str) -> str:
    return {"error": "error", "warning": "warning", "note": "note"}[severity]
