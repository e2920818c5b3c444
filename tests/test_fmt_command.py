"""`macoplanner fmt PATH... [--check|--diff|--write]`: exit codes, output, atomic writes."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from macoplanner.cli import fmt as command
from macoplanner.cli import main

UGLY = "device d {state a:bool  # why\n  control B: button}\n"
PRETTY = "device d {\n  state a: bool  # why\n  control B: button\n}\n"
BROKEN = "device d { state a: }\n"


@pytest.fixture
def specs(tmp_path: Path) -> Path:
    (tmp_path / "ugly.maco").write_text(UGLY)
    (tmp_path / "pretty.maco").write_text(PRETTY)
    (tmp_path / "notes.txt").write_text("not a spec")
    return tmp_path


def test_check_lists_files_that_would_change(specs: Path, capsys) -> None:
    assert main(["fmt", "--check", str(specs)]) == 1
    out, err = capsys.readouterr()
    assert "ugly.maco" in out and "pretty.maco" not in out
    assert "1 file(s) would be reformatted, 1 already formatted" in err
    assert (specs / "ugly.maco").read_text() == UGLY  # --check never writes


def test_check_passes_on_formatted_files(specs: Path, capsys) -> None:
    assert main(["fmt", "--check", str(specs / "pretty.maco")]) == 0


def test_diff_is_a_unified_diff(specs: Path, capsys) -> None:
    assert main(["fmt", "--diff", str(specs)]) == 1
    out, _ = capsys.readouterr()
    assert out.startswith("--- ") and "+++ " in out and "@@" in out
    assert "-device d {state a:bool  # why\n" in out and "+  state a: bool  # why\n" in out
    assert main(["fmt", "--diff", str(specs / "pretty.maco")]) == 0


def test_write_rewrites_in_place_keeping_the_mode(specs: Path, capsys) -> None:
    ugly = specs / "ugly.maco"
    ugly.chmod(0o640)
    assert main(["fmt", "--write", str(specs)]) == 0
    assert ugly.read_text() == PRETTY
    assert stat.S_IMODE(ugly.stat().st_mode) == 0o640
    assert sorted(p.name for p in specs.iterdir()) == ["notes.txt", "pretty.maco", "ugly.maco"]
    assert "reformatted" in capsys.readouterr().out
    assert main(["fmt", "--check", str(specs)]) == 0


def test_write_follows_symlinks(specs: Path) -> None:
    link = specs / "link.maco"
    link.symlink_to(specs / "ugly.maco")
    assert main(["fmt", "--write", str(link)]) == 0
    assert link.is_symlink() and (specs / "ugly.maco").read_text() == PRETTY


def test_without_a_flag_the_formatted_text_goes_to_stdout(specs: Path, capsys) -> None:
    assert main(["fmt", str(specs / "ugly.maco")]) == 0
    assert capsys.readouterr().out == PRETTY
    assert (specs / "ugly.maco").read_text() == UGLY


def test_syntax_errors_exit_2_and_touch_nothing(specs: Path, capsys) -> None:
    bad = specs / "bad.maco"
    bad.write_text(BROKEN)
    assert main(["fmt", "--write", str(specs)]) == 2
    _, err = capsys.readouterr()
    assert "bad.maco:1:21: error[E001]" in err and "^" in err
    assert bad.read_text() == BROKEN
    assert (specs / "ugly.maco").read_text() == PRETTY  # the good files are still formatted
    assert main(["fmt", "--check", str(bad)]) == 2


def test_missing_paths_are_input_errors(tmp_path: Path, capsys) -> None:
    assert main(["fmt", "--check", str(tmp_path / "nope.maco")]) == 2
    assert "no such file or folder" in capsys.readouterr().err
    assert main(["fmt", "--check", str(tmp_path)]) == 2  # a folder without specs


def test_crlf_files_keep_their_line_ends(tmp_path: Path) -> None:
    f = tmp_path / "dos.maco"
    f.write_bytes(UGLY.replace("\n", "\r\n").encode())
    assert main(["fmt", "--write", str(f)]) == 0
    assert f.read_bytes() == PRETTY.replace("\n", "\r\n").encode()
    assert main(["fmt", "--check", str(f)]) == 0


def test_a_failed_write_leaves_the_file_and_no_temp_file(specs: Path, monkeypatch) -> None:
    def boom(src: str, dst: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", boom)
    assert main(["fmt", "--write", str(specs / "ugly.maco")]) == 2
    assert (specs / "ugly.maco").read_text() == UGLY
    assert sorted(p.name for p in specs.iterdir()) == ["notes.txt", "pretty.maco", "ugly.maco"]


def test_a_formatter_bug_is_an_internal_error_not_a_rewrite(specs: Path, monkeypatch,
                                                            capsys) -> None:
    monkeypatch.setattr(command, "format_parsed", lambda pf: "device other {}\n")
    assert main(["fmt", "--write", str(specs / "ugly.maco")]) == 3
    assert "would change its meaning" in capsys.readouterr().err
    assert (specs / "ugly.maco").read_text() == UGLY


def _imported_after(code: str, *modules: str) -> list[str]:
    import subprocess
    import sys

    probe = f"import sys; {code}; print(sorted(m for m in {modules!r} if m in sys.modules))"
    root = Path(__file__).resolve().parents[1]
    out = subprocess.run([sys.executable, "-c", probe], cwd=root, capture_output=True,
                         text=True, check=True).stdout
    return eval(out)


def test_fmt_imports_nothing_heavy() -> None:
    run = ("from macoplanner.cli import main; "
           "main(['fmt', '--check', 'tests/specs/example.maco'])")
    assert _imported_after(run, "torch", "mujoco", "open3d", "hypothesis") == []
    mine = ("import macoplanner.cli.fmt, macoplanner.ir_schema.graph, "
            "macoplanner.ir_schema.compare")
    assert _imported_after(mine, "networkx", "jsonschema") == []
