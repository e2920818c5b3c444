"""The lint benchmark measures a realistic spec only while that spec is lint-clean: a change to
the language or to lint that breaks the generated spec fails here, not at benchmark time."""

from __future__ import annotations

from pathlib import Path

from bench_support import load_benchmark
from macoplanner.cli import main


def test_the_generated_benchmark_spec_is_lint_clean(tmp_path: Path, capsys) -> None:
    lines, devices = load_benchmark("lint_bench").generate(tmp_path, 600)
    assert lines >= 600 and devices >= 2
    rc = main(["lint", "--no-audit", "--fail-level", "warning", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "0 errors, 0 warnings" in out
