"""Lint locates names by the spans the parser records, never by searching the spec text.

Two guards: no lint module imports `re` (nor do the old text-search helpers come back), and
every span the parser records for the shipped specs and the test fixtures covers exactly the
text of the name it is recorded for.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

import pytest
from pydantic import BaseModel

from macoplanner.compiler.lint.context import Lint
from macoplanner.compiler.lint.source import SourceText
from macoplanner.grammar.loader import load_spec
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.span import Span

ROOT = Path(__file__).parent.parent
LINT = ROOT / "src" / "macoplanner" / "compiler" / "lint"
FIXTURES = ROOT / "tests" / "specs"
SPEC_DIRS = [ROOT / "specs", FIXTURES / "example.maco", *sorted(
    p for p in FIXTURES.iterdir() if p.is_dir() and p.name != "syntax")]  # syntax: no IR


def _imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("path", sorted(LINT.glob("*.py")), ids=lambda p: p.name)
def test_lint_module_imports_no_regex(path: Path) -> None:
    assert not {"re", "regex"} & _imports(path), f"{path.name} imports a regex module"


def test_text_search_helpers_are_gone() -> None:
    for gone in ("find", "find_regex", "_first"):
        assert not hasattr(SourceText, gone), gone
    assert not hasattr(Lint, "name_at")


def _with_spans(obj: object) -> Iterator[M.Item | M.Manual | M.Provenance]:
    """Every IR node below `obj` (itself included) that records name spans."""
    stack = [obj]
    while stack:
        o = stack.pop()
        if isinstance(o, BaseModel):
            if isinstance(o, M.Item | M.Manual | M.Provenance):
                yield o
            stack.extend(getattr(o, f) for f in type(o).model_fields)
        elif isinstance(o, tuple | list):
            stack.extend(o)
        elif isinstance(o, dict):
            stack.extend(o.values())


def _expected(item: M.Item | M.Manual | M.Provenance, role: str) -> str:
    """The text a span recorded under `role` must cover."""
    field, _, key = role.partition(".")
    if field == "kw":
        return key
    if field == "given":
        return key
    if isinstance(item, M.ProcStep) and role == "branch":
        assert item.guard is not None
        b = item.guard.branch
        return str(b.step) if b.kind == "goto" else str(b.procedure)
    if isinstance(item, M.Provenance) and role == "lines":
        a, b = item.lines
        return str(a) if a == b else f"{a}-{b}"
    if isinstance(item, M.Provenance) and role == "quote":
        assert item.quote is not None
        return '"' + item.quote.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(item, M.Waiver) and role == "reason":
        return '"' + item.reason.replace("\\", "\\\\").replace('"', '\\"') + '"'
    value = getattr(item, "interval" if isinstance(item, M.Parameter) and role == "range"
                    else field, None)
    if value is None and isinstance(item, M.Control):
        value = getattr(item.geometry, field)
    if key:
        value = value[int(key)]
    return str(value)


def _text(sources: dict[str, SourceText], span: Span) -> str:
    src = sources[span.file]
    return src.text[src.offset(span.line, span.column):src.offset(span.end_line,
                                                                   span.end_column)]


def _covers(text: str, item: M.Item | M.Manual | M.Provenance, role: str) -> bool:
    if role == "range":  # an interval: its bounds as written
        lo, hi = (float(x) for x in re.fullmatch(r"\[\s*(\S+)\s*,\s*(\S+)\s*\]", text).groups())
        return str((lo, hi)) == _expected(item, role)
    return text == _expected(item, role)


@pytest.mark.parametrize("where", SPEC_DIRS, ids=lambda p: p.name)
def test_every_recorded_span_covers_its_name(where: Path) -> None:
    result = load_spec([str(where)])
    sources = {f: SourceText(f, pf.text) for f, pf in result.files.items()}
    checked = 0
    for device in result.spec.devices:
        assert device.spans.get("name") is not None
        for item in _with_spans(device):
            for role, span in item.spans.items():
                assert _covers(_text(sources, span), item, role), (role, span)
                checked += 1
    assert checked > 0
