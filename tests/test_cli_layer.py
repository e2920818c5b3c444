"""The verb layer is written once: one `--format` option, one base for unusable input, one
guard that maps it to exit 2 and any other error to exit 3 (never a verdict)."""

from __future__ import annotations

import argparse
import ast
import contextlib
import io
import json
import re
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from macoplanner.cli import VERBS, build_parser, main
from macoplanner.cli.common import HUMAN_JSON, WITH_SARIF, ExitCode, UsageError
from macoplanner.compiler.semantics.cache import UnknownDevice
from macoplanner.compiler.semantics.compiled import CompileError
from macoplanner.compiler.semantics.plans import InputError
from macoplanner.compiler.semantics.rollout import SpecModelError
from macoplanner.grammar.diagnostics import SpecError, UnusableInput
from macoplanner.planner_bridge.goal import GoalError
from macoplanner.planner_bridge.llm import LLMConfigError

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "src" / "macoplanner"
SPECS = ROOT / "specs"
GENERATOR = [str(SPECS / "generator.maco"), str(SPECS / "generator_tests.maco")]
STOP_PLAN = str(ROOT / "examples" / "generator_stop.json")
TASK = str(ROOT / "examples" / "generator_task.json")
LOCATED = re.compile(r"^[^:\n]+:\d+:\d+: error\[E\d{3}\]: \S", re.M)
CLEAR = re.compile(r"^error: \S", re.M)

# verb → the --format choices it offers (ltl: on `ltl dfa`, the sub-verb with a choice)
FORMATS = {"lint": WITH_SARIF, "check": WITH_SARIF, "fmt": HUMAN_JSON, "test": HUMAN_JSON,
           "export": HUMAN_JSON, "reach": HUMAN_JSON, "plan": HUMAN_JSON, "fuzz": HUMAN_JSON,
           "ltl": ("dot", "json", "hoa")}

INPUT_ERRORS = (SpecError, CompileError, InputError, UnknownDevice, UsageError, SpecModelError,
                GoalError, LLMConfigError)
# A class named like one of these means "the input cannot be used". The reference verifier's
# own RefInputError/RefSpecError are verdict categories of an independent implementation
# (it may import nothing of the optimized path) and never reach a verb.
SYNONYM = re.compile(r"(Input|Usage|Spec|Load|Compile|Goal|Config)\w*Error$|Unusable|^Unknown[A-Z]")


@pytest.fixture(autouse=True)
def _cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MACOPLANNER_CACHE_DIR", str(tmp_path / "cache"))


def _subparsers(p: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            return dict(a.choices)
    return {}


def _format_choices(verb: str) -> tuple[str, ...] | None:
    p = _subparsers(build_parser([verb]))[verb]
    if verb == "ltl":
        p = _subparsers(p)["dfa"]
    for a in p._actions:
        if "--format" in a.option_strings:
            return tuple(a.choices or ())
    return None


def test_every_verb_has_format() -> None:
    assert set(FORMATS) == set(VERBS)
    assert {v: _format_choices(v) for v in VERBS} == FORMATS


def test_exit_codes_are_one_enum() -> None:
    assert [(c.name, int(c)) for c in ExitCode] == [("OK", 0), ("NO", 1), ("INPUT", 2),
                                                    ("INTERNAL", 3)]
    stray = [f"{p.relative_to(PKG)}:{n}" for p in sorted(PKG.rglob("*.py"))
             for n, line in enumerate(p.read_text().splitlines(), 1)
             if re.search(r"\bEXIT_[A-Z]+\s*[,=]", line)]
    assert not stray, stray


def test_input_errors_derive_from_the_one_base() -> None:
    for cls in INPUT_ERRORS:
        assert issubclass(cls, UnusableInput), cls


def test_no_other_input_error_classes() -> None:
    found = set()
    for path in sorted(PKG.rglob("*.py")):
        if path.parent == PKG / "checker" / "reference":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and SYNONYM.search(node.name):
                found.add(node.name)
    assert found == {c.__name__ for c in INPUT_ERRORS} | {"UnusableInput"}


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def _assert_unusable(rc: int, out: str, err: str) -> None:
    assert rc == ExitCode.INPUT, (out, err)
    assert "Traceback" not in out + err
    assert LOCATED.search(out + err) or CLEAR.search(err), (out, err)


def _file(tmp: Path, name: str, text: str) -> str:
    p = tmp / name
    p.write_text(text, encoding="utf-8")
    return str(p)


MISSING = "missing.json"
UNKNOWN = json.dumps({"device": "toaster", "initial_state": {}, "goal": {"load": "ON"},
                      "steps": [{"action": "press", "target": "OFF_BUTTON"}]})

# (verb, argv given a folder): one unusable input per verb and kind
CASES: dict[str, Callable[[Path], list[str]]] = {
    "lint missing": lambda t: ["lint", str(t / "missing.maco")],
    "fmt missing": lambda t: ["fmt", str(t / "missing.maco")],
    "test missing": lambda t: ["test", str(t / "missing.maco")],
    "check missing": lambda t: ["check", str(t / MISSING), "--specs", str(SPECS)],
    "check bad json": lambda t: ["check", _file(t, "p.json", "{\"device\": "),
                                 "--specs", str(SPECS)],
    "check unknown device": lambda t: ["check", _file(t, "p.json", UNKNOWN),
                                       "--specs", str(SPECS)],
    "ltl missing": lambda t: ["ltl", "check", "a", "--traces", str(t / "t.jsonl")],
    "ltl bad json": lambda t: ["ltl", "check", "a", "--traces", _file(t, "t.jsonl", "[[\n")],
    "export missing": lambda t: ["export", "pddl", "--specs", str(SPECS), "--device",
                                 "generator", "--task", str(t / MISSING), "-o", str(t / "o")],
    "export unknown device": lambda t: ["export", "pddl", "--specs", str(SPECS), "--device",
                                        "toaster", "-o", str(t / "o")],
    "reach missing": lambda t: ["reach", str(t / MISSING), "--specs", str(SPECS)],
    "reach bad json": lambda t: ["reach", _file(t, "t.json", "{,}"), "--specs", str(SPECS)],
    "reach unknown device": lambda t: ["reach", _file(t, "t.json", UNKNOWN),
                                       "--specs", str(SPECS)],
    "plan missing": lambda t: ["plan", "stop", "--specs", str(SPECS), "--state",
                               str(t / MISSING)],
    "plan bad json": lambda t: ["plan", "stop", "--specs", str(SPECS), "--state",
                                _file(t, "s.json", "[1,")],
    "plan unknown device": lambda t: ["plan", "stop", "--specs", str(SPECS), "--device",
                                      "toaster", "--state", _file(t, "s.json", "{}")],
    "fuzz missing": lambda t: ["fuzz", "--specs", str(t / "missing.maco"), "--examples", "1"],
    "fuzz unknown device": lambda t: ["fuzz", "--specs", str(SPECS), "--device", "toaster",
                                      "--examples", "1"],
}


def test_every_verb_has_an_unusable_input_case() -> None:
    assert {c.split()[0] for c in CASES} == set(VERBS)


@pytest.mark.parametrize("case", sorted(CASES))
def test_unusable_input_is_exit_2_with_a_located_or_clear_error(case: str,
                                                                tmp_path: Path) -> None:
    _assert_unusable(*_run(CASES[case](tmp_path)))


def _not_json(text: str) -> bool:
    try:
        json.loads(text)
    except ValueError:
        return True
    return False


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(max_size=40).filter(_not_json),
       verb=st.sampled_from(["check", "reach", "plan", "export"]),
       fmt=st.sampled_from(HUMAN_JSON))
def test_any_broken_json_document_is_located(tmp_path: Path, text: str, verb: str,
                                             fmt: str) -> None:
    doc = _file(tmp_path, "doc.json", text)
    argv = {"check": ["check", doc, "--specs", str(SPECS)],
            "reach": ["reach", doc, "--specs", str(SPECS)],
            "plan": ["plan", "stop", "--specs", str(SPECS), "--state", doc],
            "export": ["export", "pddl", "--specs", str(SPECS), "--device", "generator",
                       "--task", doc, "-o", str(tmp_path / "o")]}[verb]
    rc, out, err = _run([*argv, "--format", fmt])
    _assert_unusable(rc, out, err)
    assert re.search(r"doc\.json:\d+:\d+: error\[E100\]", err), err
    if fmt == "json":  # the machine format gets the same diagnostics
        assert [d["code"] for d in json.loads(out)] == ["E100"]


# (argv, the verb's core that the injected error replaces)
CORES: dict[str, tuple[Callable[[Path], list[str]], str]] = {
    "lint": (lambda t: ["lint", str(SPECS / "generator.maco")],
             "macoplanner.compiler.lint.checks.static_checks"),
    "fmt": (lambda t: ["fmt", str(SPECS / "generator.maco")],
            "macoplanner.cli.fmt.format_parsed"),
    "test": (lambda t: ["test", *GENERATOR], "macoplanner.checker.testrun.run_device"),
    "check": (lambda t: ["check", STOP_PLAN, "--specs", str(SPECS), "--format", "json"],
              "macoplanner.checker.verify.check"),
    "ltl": (lambda t: ["ltl", "sat", "F a"], "macoplanner.compiler.ltlf.dfa.compile_dfa"),
    "export": (lambda t: ["export", "pddl", "--specs", str(SPECS), "--device", "generator",
                          "-o", str(t / "o")], "macoplanner.cli.export.export"),
    "reach": (lambda t: ["reach", TASK, "--specs", str(SPECS)],
              "macoplanner.planner_bridge.fast_downward.solve_task"),
    "plan": (lambda t: ["plan", "stop the generator", "--specs", str(SPECS), "--state",
                        _file(t, "s.json", "{}"), "--device", "generator"],
             "macoplanner.planner_bridge.session.open_session"),
    "fuzz": (lambda t: ["fuzz", "--specs", GENERATOR[0], "--examples", "1", "-o",
                        str(t / "f")], "macoplanner.checker.fuzz_run.fuzz_device"),
}


def _inject(monkeypatch: pytest.MonkeyPatch, target: str, error: BaseException) -> None:
    def boom(*_a: object, **_k: object) -> None:
        raise error

    monkeypatch.setattr(target, boom)


@pytest.mark.parametrize("verb", sorted(CORES))
def test_an_internal_error_is_exit_3_and_never_a_verdict(
        verb: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assert set(CORES) == set(VERBS)
    argv, core = CORES[verb]
    _inject(monkeypatch, core, RuntimeError("injected"))
    rc, out, err = _run(argv(tmp_path))
    assert rc == ExitCode.INTERNAL, (out, err)
    assert "accepted" not in out.lower() and "verified" not in out.lower()
    assert "internal error: RuntimeError: injected" in err
    assert "NOT accepted" in err


@pytest.mark.parametrize(("error", "code"), [(KeyboardInterrupt(), 130),
                                             (BrokenPipeError(), 0),
                                             (UsageError("no way"), 2)])
def test_the_guard_maps_interrupts_and_pipes(error: BaseException, code: int, tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    argv, core = CORES["check"]
    _inject(monkeypatch, core, error)
    rc, out, err = _run(argv(tmp_path))
    assert rc == code and "Traceback" not in err and out == ""


def test_lint_and_check_share_one_sarif_writer(tmp_path: Path) -> None:
    bad = _file(tmp_path, "bad.json", json.dumps({
        "device": "generator", "initial_state": {"engine": "RUNNING", "load": "ON"},
        "steps": [{"action": "press", "target": "OFF_BUTTON"}]}))
    rc, check_out, _ = _run(["check", bad, "--specs", str(SPECS), "--format", "sarif"])
    assert rc == ExitCode.NO
    rc, lint_out, _ = _run(["lint", "--format", "sarif",
                            str(ROOT / "tests" / "specs" / "lint" / "e010_undefined_name.maco")])
    assert rc == ExitCode.NO

    def shape(text: str) -> tuple[object, ...]:
        doc = json.loads(text)
        driver = dict(doc["runs"][0]["tool"]["driver"])
        rules = driver.pop("rules")
        result = doc["runs"][0]["results"][0]
        return (doc["$schema"], doc["version"], driver, sorted(rules[0]),
                sorted(result["locations"][0]["physicalLocation"]["region"]))

    assert shape(check_out) == shape(lint_out)


def test_fmt_json_is_one_document_per_run(tmp_path: Path) -> None:
    ugly = _file(tmp_path, "ugly.maco", "device d {state a:bool\n  control B: button}\n")
    broken = _file(tmp_path, "broken.maco", "device d { state a: }\n")
    rc, out, err = _run(["fmt", "--check", "--format", "json", ugly, broken])
    doc = json.loads(out)
    assert rc == ExitCode.INPUT and "broken.maco:1:" in err
    assert doc["files"] == [{"path": ugly, "changed": True}]
    assert [(d["file"], d["code"]) for d in doc["diagnostics"]] == [(broken, "E001")]
    rc, out, _ = _run(["fmt", "--format", "json", ugly])
    assert rc == ExitCode.OK
    assert json.loads(out)["files"][0]["formatted"].startswith("device d {\n  state a: bool")
