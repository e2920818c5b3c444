"""The `lint` verb: load, check, render, and turn findings into the exit code.

Exit 0: no finding at or above `--fail-level`; 1: findings; 2: the specs cannot be used
(unreadable or unparsable files, no files, usage errors) or `--explain` of an unknown code.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from macoplanner.cli.common import ExitCode, UsageError
from macoplanner.grammar.diagnostics import (
    SEVERITY_RANK,
    Diagnostic,
    did_you_mean,
    json_text,
    render_human,
    render_sarif,
    sort_key,
)

if TYPE_CHECKING:
    from macoplanner.grammar.loader import LoadResult

USAGE = ("usage: macoplanner lint [--format {human,json,sarif}] [--fail-level {error,warning}] "
         "[--summary] [--audit | --no-audit] [--no-semantic] PATH...\n       macoplanner lint --explain CODE")
SEMANTIC_MODULE = "macoplanner.compiler.lint.semantic"


def run_lint(args: argparse.Namespace) -> int:
    explain = getattr(args, "explain", None)
    if explain:
        return explain_code(explain)
    paths: Sequence[str] = getattr(args, "paths", None) or []
    if not paths:
        print(USAGE, file=sys.stderr)
        raise UsageError("lint needs at least one spec file or folder")
    fmt = getattr(args, "format", "human") or "human"
    from macoplanner.grammar.loader import load_spec, spec_files

    files, _ = spec_files(paths)
    result = load_spec(paths)
    if not files and result.ok:
        raise UsageError(f"no .maco files in {', '.join(paths)}")
    if not result.ok:  # the findings of a load are lint's answer, in lint's format
        diags = sorted(set(result.diagnostics), key=sort_key)
        _emit(fmt, diags, result.sources(), len(result.files), {})
        return ExitCode.INPUT

    from macoplanner.compiler.lint.checks import static_checks
    from macoplanner.compiler.lint.inventory import inventory

    audit = not getattr(args, "no_audit", False)
    report = static_checks(result, audit=audit)
    diags = report.diagnostics
    if not getattr(args, "no_semantic", False) and not _has_errors(diags):
        diags = sorted(set(diags) | set(_semantic(result)), key=sort_key)
    extras: dict[str, Any] = {}
    if getattr(args, "summary", False):
        extras["summary"] = [inventory(d, report.coverage[d.name]) for d in result.spec.devices]
    if getattr(args, "audit", False):
        extras["audit"] = report.audit
    _emit(fmt, diags, result.sources(), len(result.files), extras)
    threshold = SEVERITY_RANK[getattr(args, "fail_level", "error") or "error"]
    failing = any(SEVERITY_RANK[d.severity] >= threshold for d in diags)
    return ExitCode.NO if failing else ExitCode.OK


def _has_errors(diags: Sequence[Diagnostic]) -> bool:
    return any(d.severity == "error" for d in diags)


def _semantic(result: LoadResult) -> list[Diagnostic]:
    """The semantic layer, if installed (another module; see `lint/__init__.py`)."""
    if importlib.util.find_spec(SEMANTIC_MODULE) is None:
        return []
    from macoplanner.checker.verify import check

    module = importlib.import_module(SEMANTIC_MODULE)
    return list(module.semantic_checks(result, verify=check))


def explain_code(code: str) -> int:
    from macoplanner.grammar.codes import CODES, explain

    text = explain(code.strip())
    if text is None:
        guess = did_you_mean(code.strip().upper(), CODES)
        raise UsageError(f"unknown diagnostic code '{code}'"
                         + (f" (did you mean {guess}?)" if guess else ""))
    print(text)
    return ExitCode.OK


def summary_line(diags: Sequence[Diagnostic], files: int) -> str:
    errors = sum(d.severity == "error" for d in diags)
    warnings = sum(d.severity == "warning" for d in diags)
    return (f"{errors} error{'' if errors == 1 else 's'}, "
            f"{warnings} warning{'' if warnings == 1 else 's'} "
            f"in {files} file{'' if files == 1 else 's'}")


def _emit(fmt: str, diags: list[Diagnostic], sources: dict[str, str], files: int,
          extras: dict[str, Any]) -> None:
    """`extras`: the `--summary` inventory rows and the `--audit` rows, when asked for."""
    rows, audit = extras.get("summary"), extras.get("audit")
    if fmt in ("json", "sarif"):
        props: dict[str, Any] = {}
        if rows is not None:
            props["summary" if fmt == "json" else "inventory"] = rows
        if audit is not None:  # JSON lists every statement; SARIF carries the counts
            props["audit"] = [r.to_json(listing=fmt == "json") for r in audit]
    if fmt == "json":
        records = [d.to_json() for d in diags]
        sys.stdout.write(json_text({"diagnostics": records, **props} if props else records))
    elif fmt == "sarif":
        sys.stdout.write(render_sarif(diags, properties=props or None))
    else:
        if diags:
            print(render_human(diags, sources))
        print(summary_line(diags, files))
        if rows is not None:
            from macoplanner.compiler.lint.inventory import render_table

            print()
            print(render_table(rows))
        if audit is not None:
            from macoplanner.compiler.lint.audit import render_audit

            print()
            print(render_audit(audit))
