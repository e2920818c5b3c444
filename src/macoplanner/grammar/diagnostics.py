"""Diagnostics: one record for parse errors, lint findings and plan errors, three writers.

Human form: `file:line:col: error[E0xx]: message`, the source line, a caret under the span and
a `help:` line. JSON is a list of records; SARIF 2.1.0 is what GitHub code scanning accepts.
Lines and columns are 1-based; `end_column` is exclusive. These are the only writers: lint
findings, check reports and input errors all go through `render_human`, `json_text` and
`render_sarif`, so every verb's output of one format reads the same.

`UnusableInput` is the one error for "the input cannot be used" (exit 2, never a verdict, never
a traceback): every such error of the package derives from it, carrying diagnostics where the
problem can be located and a clear message where it cannot.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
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


class UnusableInput(Exception):
    """Input that cannot be used: a spec, a document, a formula or a command line (exit 2).

    `diagnostics` locate the problem (file:line:col, code, message, help) in `sources` (file →
    text, for the caret; a missing file is read from disk); with no diagnostics the message
    alone is the error. Subclasses that know more compute both from what they carry.
    """

    def __init__(self, message: str = "", diagnostics: Sequence[Diagnostic] = (),
                 sources: Mapping[str, str] | None = None) -> None:
        self._diagnostics = list(diagnostics)
        self._sources = dict(sources or {})
        super().__init__(message or "; ".join(d.message for d in self._diagnostics))

    @property
    def diagnostics(self) -> list[Diagnostic]:
        return self._diagnostics

    @property
    def sources(self) -> dict[str, str]:
        return self._sources


class SpecError(UnusableInput):
    """Spec text that cannot be parsed, loaded or compiled; always located."""

    def __init__(self, diagnostics: Sequence[Diagnostic],
                 sources: Mapping[str, str] | None = None) -> None:
        super().__init__("", diagnostics, sources)


def did_you_mean(word: str, candidates: Iterable[str]) -> str | None:
    """The closest declared name, for `help: did you mean ...?`."""
    pool = list(dict.fromkeys(candidates))
    import difflib  # only when a name is wrong: kept off the check path's start-up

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


def json_text(value: object, *, lines: bool = False, sort_keys: bool = False) -> str:
    """The one JSON emitter: indented (one compact document per line for JSON lines), UTF-8
    kept as is, ending in a newline."""
    return json.dumps(value, indent=None if lines else 2, ensure_ascii=False,
                      sort_keys=sort_keys) + "\n"


def render_json(diags: Sequence[Diagnostic]) -> str:
    return json_text([d.to_json() for d in diags])


@dataclass(frozen=True)
class SarifRule:
    """A SARIF reporting descriptor: a diagnostic code, or a rule of a check report."""

    id: str
    name: str
    summary: str
    explanation: str
    severity: str = "error"


def _code_rule(code: str) -> SarifRule:
    from macoplanner.grammar.codes import CODES

    c = CODES.get(code)
    if c is None:
        return SarifRule(code, code, code, code)
    return SarifRule(code, c.name, c.summary, c.explanation, c.severity)


def sarif_location(file: str, region: Mapping[str, int]) -> dict[str, object]:
    return {"physicalLocation": {"artifactLocation": {"uri": file.replace("\\", "/")},
                                 "region": dict(region)}}


def render_sarif(diags: Sequence[Diagnostic], *, rules: Sequence[SarifRule] | None = None,
                 extras: Sequence[Mapping[str, object]] | None = None,
                 properties: Mapping[str, object] | None = None) -> str:
    """SARIF 2.1.0 of `diags`: one result each (plus its `extras` entry, e.g. properties or
    related locations); `rules` default to the diagnostic codes' table; `properties` go on
    the run."""
    from macoplanner import __version__

    if rules is None:
        rules = [_code_rule(code) for code in sorted({d.code for d in diags})]
    index = {r.id: i for i, r in enumerate(rules)}
    results = []
    for k, d in enumerate(diags):
        end_column = max(d.end_column, d.column + 1) if d.end_line == d.line else d.end_column
        result: dict[str, object] = {
            "ruleId": d.code,
            "ruleIndex": index[d.code],
            "level": d.severity,
            "message": {"text": d.message + (f" (help: {d.help})" if d.help else "")},
            "locations": [sarif_location(d.file, {
                "startLine": d.line, "startColumn": d.column,
                "endLine": d.end_line, "endColumn": end_column})],
        }
        if extras is not None:
            result.update(extras[k])
        results.append(result)
    run: dict[str, object] = {
        "tool": {"driver": {
            "name": "macoplanner",
            "version": __version__,
            "informationUri": "https://github.com/XinGP/MaCoPlanner",
            "rules": [{
                "id": r.id,
                "name": r.name,
                "shortDescription": {"text": r.summary},
                "fullDescription": {"text": r.explanation},
                "defaultConfiguration": {"level": r.severity},
            } for r in rules],
        }},
        "results": results,
    }
    if properties is not None:
        run["properties"] = dict(properties)
    return json_text({"$schema": "https://json.schemastore.org/sarif-2.1.0.json",
                      "version": "2.1.0", "runs": [run]})
