"""`macoplanner lint` as users run it: exit codes, renderings, --explain, --summary, the hook."""

from __future__ import annotations

import importlib.machinery
import json
import shutil
import sys
import types
from pathlib import Path

import pytest

from macoplanner.cli import main

SPECS = Path(__file__).parent / "specs"

GOLDEN_SPEC = """\
device g {
  manual m "g.md"
  state load: enum {OFF, ON} = OFF @m:1 "the load is off"
  control LOAD_SWITCH: switch {OFF, ON} { bind load } @m:2
  action toggle(LOAD_SWICH, ON) { requires load == OF } @m:2
  rule r: forbid toggle(LOAD_SWITCH, ON) when load == ON
}
"""
GOLDEN_MANUAL = "The load is off or on.\nThe LOAD switch connects the load.\n"

GOLDEN_HUMAN = """\
g.maco:3:41: error[E042]: the quote is not in g.md line 1
    3 |   state load: enum {OFF, ON} = OFF @m:1 "the load is off"
      |                                         ^^^^^^^^^^^^^^^^^
      = help: the closest line is 1: "The load is off or on."
g.maco:5:17: error[E010]: undefined control 'LOAD_SWICH'
    5 |   action toggle(LOAD_SWICH, ON) { requires load == OF } @m:2
      |                 ^^^^^^^^^^
      = help: did you mean 'LOAD_SWITCH'?
g.maco:5:52: error[E012]: 'OF' is not a value of load
    5 |   action toggle(LOAD_SWICH, ON) { requires load == OF } @m:2
      |                                                    ^^
      = help: did you mean 'OFF'?
g.maco:6:8: warning[W040]: rule r has no provenance
    6 |   rule r: forbid toggle(LOAD_SWITCH, ON) when load == ON
      |        ^
      = help: cite the manual lines it comes from: @m:LINE "quote"
3 errors, 1 warning in 1 file
"""


@pytest.fixture
def golden(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "g.maco").write_text(GOLDEN_SPEC)
    (tmp_path / "g.md").write_text(GOLDEN_MANUAL)
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture
def example(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    for name in ("example.maco", "example.md"):
        shutil.copy(SPECS / name, tmp_path / name)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    rc = main(["lint", "--no-audit", *argv])  # the fixtures' manuals are not audited
    out, err = capsys.readouterr()
    return rc, out, err


# ------------------------------------------------------------------ human output


def test_golden_human_rendering(golden: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run(capsys, "g.maco")
    assert (rc, err) == (1, "")
    assert out == GOLDEN_HUMAN


def test_misspelled_control_in_a_procedure(example: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    text = (example / "example.maco").read_text()
    bad = text.replace("step 3: toggle(LOAD_SWITCH, ON)", "step 3: toggle(LOAD_SWTICH, ON)")
    assert bad != text
    (example / "example.maco").write_text(bad)
    line = next(i for i, ln in enumerate(bad.splitlines(), 1) if "LOAD_SWTICH" in ln)
    column = bad.splitlines()[line - 1].index("LOAD_SWTICH") + 1
    rc, out, _ = run(capsys, "example.maco")
    assert rc == 1
    first = out.splitlines()[0]
    assert first == (f"example.maco:{line}:{column}: error[E030]: undefined control "
                     "'LOAD_SWTICH'")
    assert "= help: did you mean 'LOAD_SWITCH'?" in out
    assert out.endswith("1 error, 0 warnings in 1 file\n")


def test_clean_example_exits_0(example: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run(capsys, "example.maco")
    assert (rc, out, err) == (0, "0 errors, 0 warnings in 1 file\n", "")


def test_fail_level_warning(capsys: pytest.CaptureFixture[str]) -> None:
    path = str(SPECS / "lint" / "w040_missing_provenance.maco")
    assert run(capsys, path)[0] == 0
    assert run(capsys, path, "--fail-level", "warning")[0] == 1
    assert run(capsys, str(SPECS / "example.maco"), "--fail-level", "warning")[0] == 0


# ------------------------------------------------------------------ unusable input: exit 2


def test_no_paths_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run(capsys)
    assert rc == 2 and out == ""
    assert err.startswith("usage: macoplanner lint")


def test_missing_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run(capsys, str(tmp_path / "nope.maco"))
    assert rc == 2
    assert "error[E002]: no such file or folder" in out


def test_folder_without_specs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = run(capsys, str(tmp_path))
    assert rc == 2 and "no .maco files" in err


def test_syntax_error_exits_2(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                              capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    Path("s.maco").write_text("device d {\n  stat x: bool\n}\n")
    rc, out, _ = run(capsys, "s.maco")
    assert rc == 2
    assert out.splitlines()[0].startswith("s.maco:2:3: error[E001]: unexpected 'stat'")
    assert "did you mean 'state'?" in out


def test_unreadable_spec_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "latin1.maco"
    p.write_bytes(b"device d { title \"\xe9\" }\n")
    rc, out, _ = run(capsys, str(p), "--format", "json")
    assert rc == 2
    assert [d["code"] for d in json.loads(out)] == ["E002"]


# ------------------------------------------------------------------ --explain


def test_explain_known_code(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run(capsys, "--explain", "e014")
    assert rc == 0
    assert out.startswith("E014 (unit-mismatch, error): ")
    assert "5 min == 300 s" in out


def test_explain_unknown_code(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run(capsys, "--explain", "E0100")
    assert rc == 2 and out == ""
    assert "unknown diagnostic code 'E0100'" in err


@pytest.mark.parametrize("code", ["E002", "E004", "E010", "E011", "E012", "E013", "E014",
                                  "E015", "E016", "E017", "E018", "E019", "E020", "E021",
                                  "E022", "E023", "E024", "E030", "E031", "W040", "E041",
                                  "E042", "E043", "E050"])
def test_every_lint_code_is_explained(code: str, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run(capsys, "--explain", code)
    assert rc == 0 and out.startswith(code) and len(out.splitlines()) >= 3


# ------------------------------------------------------------------ JSON and --summary


def test_json_records(golden: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run(capsys, "g.maco", "--format", "json")
    assert rc == 1
    records = json.loads(out)
    assert [(r["code"], r["line"], r["column"]) for r in records] == [
        ("E042", 3, 41), ("E010", 5, 17), ("E012", 5, 52), ("W040", 6, 8)]
    keys = {"file", "line", "column", "end_line", "end_column", "severity", "code", "message",
            "help"}
    assert all(keys <= set(r) for r in records)
    assert records[1] == {**records[1], "file": "g.maco", "end_line": 5, "end_column": 27,
                          "severity": "error", "message": "undefined control 'LOAD_SWICH'",
                          "help": "did you mean 'LOAD_SWITCH'?"}


SUMMARY_SPEC = """\
device small {
  manual m "m.md"
  state load: enum {OFF, ON} = OFF @m:1 "off or on"
  control LOAD_SWITCH: switch {OFF, ON} { bind load } @m:1
  mode UNLOADED = load == OFF @m:1
  mode LOADED = load == ON @m:1
  fsm loading {
    initial UNLOADED
    transition UNLOADED -> LOADED on toggle(LOAD_SWITCH, ON) @m:1
  } @m:1
  rule r: invariant load == OFF | load == ON @m:1 "The load"
}
device tiny {
  manual m "m.md"
  state b: bool @m:1
}
"""

SUMMARY_TABLE = """\
0 errors, 0 warnings in 1 file

device  T  S  P  G  rules  fsms  modes  transitions  controls  states  tests   provenance
small   0  0  0  0      1     1      2            1         1       1      0  2/6 (33.3%)
tiny    0  0  0  0      0     0      0            0         0       1      0   0/1 (0.0%)
"""


def test_summary_human(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                       capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    Path("m.md").write_text("The load is off or on.\n")
    Path("s.maco").write_text(SUMMARY_SPEC)
    rc, out, _ = run(capsys, "s.maco", "--summary", "--no-semantic")
    assert (rc, out) == (0, SUMMARY_TABLE)


def test_summary_json(example: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from macoplanner.grammar.loader import load_spec

    rc, out, _ = run(capsys, "example.maco", "--summary", "--format", "json")
    doc = json.loads(out)
    assert rc == 0 and doc["diagnostics"] == []
    (row,) = doc["summary"]
    (device,) = load_spec(["example.maco"]).spec.devices
    assert row["device"] == device.name and row["files"] == ["example.maco"]
    assert {k: row[k] for k in ("T", "S", "P", "G", "rules", "modes", "fsm_transitions",
                                "controls")} == {
        "T": len(device.procedures), "S": len(device.safety), "P": len(device.parameters),
        "G": len(device.relations), "rules": len(device.rules), "modes": len(device.modes),
        "fsm_transitions": sum(len(f.transitions) for f in device.fsms),
        "controls": len(device.controls)}
    items = row["provenance"]["items"]
    assert 0 < row["provenance"]["verified"] <= items
    assert row["provenance"]["percent"] == round(100 * row["provenance"]["verified"] / items, 1)


def test_summary_counts_a_verified_quote_only(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    Path("m.md").write_text("The load is off or on.\n")
    Path("s.maco").write_text('device d {\n  manual m "m.md"\n'
                              '  state a: bool @m:1 "off or on"\n'
                              '  state b: bool @m:1 "never said"\n'
                              '  state c: bool @m:1\n}\n')
    rc, out, _ = run(capsys, "s.maco", "--summary", "--format", "json")
    doc = json.loads(out)
    assert rc == 1 and [d["code"] for d in doc["diagnostics"]] == ["E042"]
    assert doc["summary"][0]["provenance"] == {"verified": 1, "items": 3, "percent": 33.3}


# ------------------------------------------------------------------ the semantic hook


@pytest.fixture
def semantic(monkeypatch: pytest.MonkeyPatch) -> list:
    """A stand-in `lint.semantic` module that records its calls and reports one finding."""
    from macoplanner.grammar.diagnostics import Diagnostic

    calls: list = []
    name = "macoplanner.compiler.lint.semantic"
    mod = types.ModuleType(name)
    mod.__spec__ = importlib.machinery.ModuleSpec(name, None)

    def semantic_checks(result, verify):
        calls.append(result)
        f = result.spec.devices[0].files[0]
        return [Diagnostic(f, 1, 1, 1, 7, "warning", "W062", "a vacuous rule")]

    mod.semantic_checks = semantic_checks  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, name, mod)
    return calls


def test_semantic_hook_runs_after_clean_static_checks(
        example: Path, semantic: list, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run(capsys, "example.maco")
    assert rc == 0 and len(semantic) == 1
    assert "warning[W062]: a vacuous rule" in out
    assert run(capsys, "example.maco", "--fail-level", "warning")[0] == 1
    assert run(capsys, "example.maco", "--no-semantic")[1] == "0 errors, 0 warnings in 1 file\n"
    assert len(semantic) == 2


def test_semantic_hook_skipped_on_static_errors(golden: Path, semantic: list,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    run(capsys, "g.maco")
    assert semantic == []
