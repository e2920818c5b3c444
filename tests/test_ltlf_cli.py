"""`ltl` sub-verbs through a local argparse harness (the same calls `macoplanner` makes)."""

from __future__ import annotations

import argparse
import contextlib
import io
import json
from pathlib import Path

import pytest

from macoplanner.cli import ltl as cli
from macoplanner.cli.common import run_verb


def _run(*argv: str, stdin: str | None = None,
         monkeypatch: pytest.MonkeyPatch | None = None) -> tuple[int, str, str]:
    parser = argparse.ArgumentParser(prog="macoplanner")
    sub = parser.add_subparsers(dest="verb")
    cli.add_parser(sub)
    args = parser.parse_args(list(argv))
    if stdin is not None and monkeypatch is not None:
        monkeypatch.setattr("sys.stdin", io.StringIO(stdin))
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = run_verb(args)
    return rc, out.getvalue(), err.getvalue()


def test_dfa_formats() -> None:
    rc, out, _ = _run("ltl", "dfa", "G(a -> X b)")
    assert rc == 0 and out.startswith('digraph "DFA"')
    rc, out, _ = _run("ltl", "dfa", "G(a -> X b)", "--format", "json")
    assert rc == 0 and json.loads(out)["states"] == 3
    rc, out, _ = _run("ltl", "dfa", "G(a -> X b)", "--format", "hoa")
    assert rc == 0 and out.startswith("HOA: v1")


def test_syntax_error_is_a_caret_diagnostic() -> None:
    rc, out, err = _run("ltl", "dfa", "G(a -> X b")
    assert rc == 2 and out == ""
    lines = err.splitlines()
    assert lines[0] == "<formula>:1:11: error[E001]: unexpected end of formula"
    assert "G(a -> X b" in lines[1]
    assert lines[2].rstrip().endswith("^")
    assert lines[2].index("^") == lines[1].index("G") + 10
    assert "help: expected an operator or ')'" in err
    assert "Traceback" not in err


def test_check_traces(tmp_path: Path) -> None:
    p = tmp_path / "t.jsonl"
    p.write_text('[["a"], ["b"]]\n[["a"], []]\n\n[["a"]]\n', encoding="utf-8")
    rc, out, _ = _run("ltl", "check", "G(a -> X b)", "--traces", str(p))
    assert rc == 1
    assert [json.loads(x) for x in out.splitlines()] == [
        {"accepted": True, "earliest_violation": None},
        {"accepted": False, "earliest_violation": 1},
        {"accepted": False, "earliest_violation": 0},
    ]
    good = tmp_path / "g.jsonl"
    good.write_text('[["a"], ["b"]]\n[[]]\n', encoding="utf-8")
    assert _run("ltl", "check", "G(a -> X b)", "--traces", str(good))[0] == 0


def test_check_reads_stdin(monkeypatch: pytest.MonkeyPatch) -> None:
    rc, out, _ = _run("ltl", "check", "F a", "--traces", "-", stdin='[[], ["a"]]\n',
                      monkeypatch=monkeypatch)
    assert rc == 0 and json.loads(out) == {"accepted": True, "earliest_violation": None}


@pytest.mark.parametrize(("content", "code", "where"), [
    ('[["a"]]\n[["a"], [\n', "E100", ":2:"),
    ('[]\n', "E101", ":1:1:"),
    ('{"a": 1}\n', "E101", ":1:1:"),
    ('[["a", 3]]\n', "E101", ":1:1:"),
    ('[["a"], "b"]\n', "E101", ":1:1:"),
])
def test_bad_trace_files_exit_2(tmp_path: Path, content: str, code: str, where: str) -> None:
    p = tmp_path / "bad.jsonl"
    p.write_text(content, encoding="utf-8")
    rc, out, err = _run("ltl", "check", "a", "--traces", str(p))
    assert rc == 2 and out == ""
    assert f"bad.jsonl{where}" in err and f"error[{code}]" in err
    assert "Traceback" not in err


def test_missing_trace_file(tmp_path: Path) -> None:
    rc, _, err = _run("ltl", "check", "a", "--traces", str(tmp_path / "nope.jsonl"))
    assert rc == 2 and "error[E002]" in err


def test_sat() -> None:
    rc, out, _ = _run("ltl", "sat", "a U (b & X c)")
    assert rc == 0
    doc = json.loads(out)
    assert doc["sat"] is True and doc["witness"] == [["b"], ["c"]]
    rc, out, _ = _run("ltl", "sat", "F a & G !a")
    assert rc == 1 and json.loads(out) == {"sat": False, "witness": None}


def test_equiv() -> None:
    rc, out, _ = _run("ltl", "equiv", "G a", "!F !a")
    assert rc == 0 and json.loads(out) == {"equivalent": True}
    rc, out, _ = _run("ltl", "equiv", "X a", "WX a")
    doc = json.loads(out)
    assert rc == 1 and doc["equivalent"] is False
    assert doc["trace"] == [[]] and doc["accepted_by"] == "F2"
    rc, _, err = _run("ltl", "equiv", "a", "b &")
    assert rc == 2 and err.startswith("<formula2>:1:4: error[E001]")


def test_missing_subverb() -> None:
    rc, _, err = _run("ltl")
    assert rc == 2 and "sub-verb" in err


def test_wired_into_macoplanner_main() -> None:
    from macoplanner.cli import main

    assert main(["ltl", "sat", "F a"]) == 0
    assert main(["ltl", "equiv", "a", "a"]) == 0
    assert main(["ltl", "dfa", "a &"]) == 2
