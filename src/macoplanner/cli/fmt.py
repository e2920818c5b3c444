"""`macoplanner fmt PATH... [--check|--diff|--write] [--format human|json]`.

Without a flag the formatted text goes to stdout. `--check` lists the files that would change
(exit 1), `--diff` prints unified diffs (exit 1 on changes), `--write` rewrites files
atomically. A file with syntax errors is never touched: its diagnostics are printed and the
exit code is 2. Before anything is printed or written, the output is re-parsed and must give
the same IR as the input (a formatter bug is an internal error, never a changed spec).
`--format json` prints one document instead: per file its path, whether it changes and (by
mode) the formatted text, the diff or whether it was written; and the diagnostics.
"""

from __future__ import annotations

import argparse
import difflib
import os
import stat
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from macoplanner.cli.common import ExitCode, UsageError
from macoplanner.compiler.fmt.printer import format_parsed
from macoplanner.grammar.diagnostics import Diagnostic, json_text, render_human
from macoplanner.grammar.loader import read_text, spec_files
from macoplanner.grammar.parser import parse_source
from macoplanner.ir_schema.compare import semantic_dump


class FormatterBug(RuntimeError):
    """The formatted text does not mean what the source meant (or does not parse)."""


@dataclass
class Formatted:
    path: str
    source: str
    output: str

    @property
    def changed(self) -> bool:
        return self.source != self.output


def _uses_crlf(path: str) -> bool:
    """Whether the file's first line ends in CRLF (text reads translate line ends away)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(1 << 16)
    except OSError:
        return False
    first = head.find(b"\n")
    return first > 0 and head[first - 1:first] == b"\r"


def format_text(text: str, file: str) -> tuple[str | None, list[Diagnostic]]:
    """Format one file's text (with `\n` line ends): (output, []) or (None, syntax
    diagnostics)."""
    pf = parse_source(text, file)
    if pf.diagnostics:
        return None, pf.diagnostics
    out = format_parsed(pf)
    again = parse_source(out, file)
    same_comments = sorted(c.text for c in again.comments) == sorted(c.text for c in pf.comments)
    if (again.diagnostics or not same_comments
            or semantic_dump(again.blocks) != semantic_dump(pf.blocks)):
        raise FormatterBug(f"formatting {file} would change its meaning; left untouched")
    return out, []


def write_atomic(path: str, text: str, newline: str = "\n") -> None:
    """Replace `path` by `text` all at once: temp file in the same folder, fsync, rename.
    The file keeps its mode; a symlink keeps pointing at the (rewritten) file."""
    target = Path(os.path.realpath(path))
    mode = stat.S_IMODE(target.stat().st_mode)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline=newline) as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    try:  # make the rename itself durable; not every platform can open a folder
        dir_fd = os.open(target.parent, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dir_fd)
    except OSError:
        pass
    finally:
        os.close(dir_fd)


def _diff(f: Formatted) -> str:
    return "".join(difflib.unified_diff(
        f.source.splitlines(keepends=True), f.output.splitlines(keepends=True),
        fromfile=f"{f.path} (original)", tofile=f"{f.path} (formatted)",
    ))


def run_fmt(args: argparse.Namespace) -> int:
    files, diags = spec_files(args.paths)
    sources: dict[str, str] = {}
    done: list[Formatted] = []
    for path in files:
        text, err = read_text(path)
        if err is not None:
            diags.append(err)
            continue
        sources[path] = text
        out, errors = format_text(text, path)
        if out is None:
            diags.extend(errors)
        else:
            done.append(Formatted(path, text, out))
    if not files and not diags:
        raise UsageError("no .maco files found")

    mode = next((m for m in ("check", "diff", "write") if getattr(args, m, False)), None)
    changed = [f for f in done if f.changed]
    written = [f for f in changed if _write(f, diags)] if mode == "write" else []
    if getattr(args, "format", "human") == "json":
        sys.stdout.write(json_text(_report(done, diags, mode, written)))
    elif mode == "check":
        for f in changed:
            print(f"would reformat {f.path}")
    elif mode == "diff":
        for f in changed:
            sys.stdout.write(_diff(f))
    elif mode == "write":
        for f in written:
            print(f"reformatted {f.path}")
    else:
        for f in done:
            sys.stdout.write(f.output)

    if diags:
        print(render_human(diags, sources), file=sys.stderr)
    if mode is not None:
        verb = "reformatted" if mode == "write" else "would be reformatted"
        print(f"{len(changed)} file(s) {verb}, {len(done) - len(changed)} already formatted"
              + (f", {len(files) - len(done)} with errors" if diags else ""), file=sys.stderr)
    if diags:
        return ExitCode.INPUT
    if changed and mode in ("check", "diff"):
        return ExitCode.NO
    return ExitCode.OK


def _write(f: Formatted, diags: list[Diagnostic]) -> bool:
    """Rewrite one file; a failure becomes its E002 diagnostic."""
    try:
        write_atomic(f.path, f.output, "\r\n" if _uses_crlf(f.path) else "\n")
    except OSError as e:
        diags.append(Diagnostic(f.path, 1, 1, 1, 1, "error", "E002",
                                f"cannot write {f.path}: {e.strerror or e}"))
        return False
    return True


def _report(done: list[Formatted], diags: list[Diagnostic], mode: str | None,
            written: list[Formatted]) -> dict[str, object]:
    files = []
    for f in done:
        entry: dict[str, object] = {"path": f.path, "changed": f.changed}
        if mode is None:
            entry["formatted"] = f.output
        elif mode == "diff":
            entry["diff"] = _diff(f)
        elif mode == "write":
            entry["written"] = f in written
        files.append(entry)
    return {"files": files, "diagnostics": [d.to_json() for d in diags]}
