"""The lint benchmark measures a realistic spec only while that spec is lint-clean: a change to
the language or to lint that breaks the generated spec fails here, not at benchmark time."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from macoplanner.cli import main

ROOT = Path(__file__).resolve().parent.parent


def _bench():
    spec = importlib.util.spec_from_file_location("lint_bench", ROOT / "benchmarks/lint_bench.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_generated_benchmark_spec_is_lint_clean(tmp_path: Path, capsys) -> None:
    lines, devices = _bench().generate(tmp_path, 600)
    assert lines >= 600 and devices >= 2
    rc = main(["lint", "--fail-level", "warning", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "0 errors, 0 warnings" in out
