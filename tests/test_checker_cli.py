"""`macoplanner check` and `macoplanner test`: outputs, exit codes, every exit-2 path."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from checker_support import FIXTURES
from macoplanner.cli import main
from macoplanner.ir_schema.plan import CheckReport

GOOD = {"device": "generator",
        "initial_state": {"engine": "RUNNING", "load": "ON", "voltage_ok": True},
        "steps": [{"action": "toggle", "target": "LOAD_SWITCH", "value": "OFF"},
                  {"action": "press", "target": "OFF_BUTTON"},
                  {"action": "verify", "condition": "LED_ON == OFF"}]}
BAD = {"device": "generator",
       "initial_state": {"engine": "RUNNING", "load": "ON", "voltage_ok": True},
       "steps": [{"action": "move_to", "target": "OFF_BUTTON"},
                 {"action": "press", "target": "OFF_BUTTON"}]}


@pytest.fixture(autouse=True)
def _cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MACOPLANNER_CACHE_DIR", str(tmp_path / "cache"))


def _write(tmp: Path, doc: Any, name: str = "plan.json") -> str:
    p = tmp / name
    p.write_text(doc if isinstance(doc, str) else json.dumps(doc, indent=1), encoding="utf-8")
    return str(p)


def check(capsys: pytest.CaptureFixture[str], plan: str, *extra: str,
          specs: str = str(FIXTURES)) -> tuple[int, str, str]:
    rc = main(["check", plan, "--specs", specs, *extra])
    out, err = capsys.readouterr()
    return rc, out, err


def test_accepted_exit_0(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = check(capsys, _write(tmp_path, GOOD))
    assert rc == 0
    assert out.splitlines()[0].endswith(": accepted (device generator, 3 steps)")


def test_rejected_exit_1_marks_the_step_and_quotes_the_manual(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = check(capsys, _write(tmp_path, BAD))
    assert rc == 1
    lines = out.splitlines()
    assert lines[0].endswith(": rejected (device generator, 2 steps, 2 violations)")
    assert "    1  move_to(OFF_BUTTON)" in lines
    assert ">>  2  press(OFF_BUTTON)" in lines
    assert ("       ltl switch_off_load_first_then_press_off: press(OFF_BUTTON) while load == ON"
            in lines)
    assert any(line.strip().startswith("manual: ") and
               '"Switch off the load before pressing the OFF button."' in line
               for line in lines)


def test_json_is_the_check_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = check(capsys, _write(tmp_path, BAD), "--format", "json")
    assert rc == 1
    doc = json.loads(out)
    CheckReport.model_validate_json(out)
    assert set(doc) == {"verdict", "device", "violations"}
    assert doc["verdict"] == "rejected" and doc["device"] == "generator"
    v = next(v for v in doc["violations"] if v["kind"] == "ltl")
    assert v["rule"] == "switch_off_load_first_then_press_off" and v["step"] == 2
    assert v["state_before"]["load"] == "ON" and v["state_before"]["engine"] == "RUNNING"
    assert v["source"] == {"file": "tests/specs/checker/generator.md", "lines": [7, 7],
                           "quote": "Switch off the load before pressing the OFF button."}
    assert [x["step"] for x in doc["violations"]] == sorted(x["step"] for x in doc["violations"])


def test_sarif(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = check(capsys, _write(tmp_path, BAD), "--format", "sarif")
    assert rc == 1
    doc = json.loads(out)
    assert doc["version"] == "2.1.0"
    results = doc["runs"][0]["results"]
    assert {r["ruleId"] for r in results} == {"switch_off_load_first_then_press_off",
                                             "generator_modes"}
    region = results[0]["locations"][0]["physicalLocation"]["region"]
    lines = Path(tmp_path / "plan.json").read_text().splitlines()
    # the region is the plan's second step, the one the violation is at
    assert lines[region["startLine"] - 1].strip() == "{"
    assert '"OFF_BUTTON"' in lines[region["startLine"] + 1]
    assert sum(line.strip() == "{" for line in lines[:region["startLine"]]) == 3
    assert results[0]["relatedLocations"][0]["physicalLocation"]["region"]["startLine"] == 7


def test_trace(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = check(capsys, _write(tmp_path, GOOD), "--trace")
    assert rc == 0
    assert "rollout:" in out
    assert "  u2  press(OFF_BUTTON)" in out
    assert "      L(x1, u2) = {load == OFF, press(OFF_BUTTON), LED_AC_OK == ON, voltage_ok}" in out
    assert "      effects: engine: RUNNING → STOPPED, voltage_ok: true → false" in out
    assert "      L_T(x3) = {load == OFF}" in out
    rc, out, err = check(capsys, _write(tmp_path, GOOD), "--trace", "--format", "json")
    assert rc == 0 and json.loads(out)["verdict"] == "accepted" and "rollout:" in err


def test_state_document_overrides_the_plan(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    state = _write(tmp_path, {"load": "OFF"}, "state.json")
    rc, _, _ = check(capsys, _write(tmp_path, BAD), "--state", state)
    assert rc == 0
    memory = _write(tmp_path, {"format": "device-memory",
                               "control_states": {"load": "OFF", "engine": "RUNNING"},
                               "timestamp": {"load": 0.0}, "now": 100.0}, "memory.json")
    rc, out, _ = check(capsys, _write(tmp_path, BAD), "--state", memory)
    assert rc == 1 and "load (stale: the reading is 100.0 s old) is unknown" in out


DIAG = re.compile(r"^(?P<file>[^\s:]+):(?P<line>\d+):(?P<col>\d+): error\[(?P<code>E\d+)\]: ")


def _diag(err: str) -> dict[str, str]:
    m = next(DIAG.match(line) for line in err.splitlines() if DIAG.match(line))
    assert m is not None, err
    return m.groupdict()


PLAN_ERRORS: list[tuple[str, Any, str, str, str]] = [
    # (id, plan, code, text on the reported line, text of the message)
    ("empty", "", "E100", "", "the file is empty"),
    ("blank", "  \n", "E100", "", "the file is empty"),
    ("invalid", '{"device": "generator",\n "steps": [}', "E100", '"steps": [}', "invalid JSON"),
    ("array", "[]", "E101", "[]", "a plan is a JSON object"),
    ("extra-top", {**GOOD, "note": 1}, "E101", '"note"', "unknown key 'note'"),
    ("extra-step", {**GOOD, "steps": [{"action": "press", "target": "OFF_BUTTON",
                                        "force": 3}]}, "E101", '"force"', "steps[0].force"),
    ("missing", {"device": "generator"}, "E101", "{", "missing key 'steps'"),
    ("steps-type", {"device": "generator", "steps": {}}, "E101", '"steps"', "steps"),
    ("unknown-action", {**GOOD, "steps": [{"action": "push", "target": "OFF_BUTTON"}]},
     "E101", '"push"', "unknown value \"push\""),
    ("missing-arg", {**GOOD, "steps": [{"action": "toggle", "target": "LOAD_SWITCH"}]},
     "E101", "{", "toggle needs value"),
    ("wrong-type", {**GOOD, "steps": [{"action": "wait", "seconds": "long"}]},
     "E101", '"seconds"', "seconds"),
    ("unknown-device", {**GOOD, "device": "generater"}, "E102", '"device"',
     "did you mean 'generator'"),
    ("unknown-control", {**GOOD, "steps": [{"action": "press", "target": "OFF_BUTON"}]},
     "E103", '"target"', "unknown control 'OFF_BUTON'"),
    ("not-a-position", {**GOOD, "steps": [{"action": "toggle", "target": "LOAD_SWITCH",
                                            "value": "HALF"}]}, "E105", '"HALF"',
     "not a position"),
    ("wrong-primitive", {**GOOD, "steps": [{"action": "press", "target": "LOAD_SWITCH"}]},
     "E101", '"action"', "press does not apply to LOAD_SWITCH"),
    ("led-action", {**GOOD, "steps": [{"action": "press", "target": "LED_ON"}]},
     "E101", '"action"', "only move_to and verify"),
    ("rotate-unit", {**GOOD, "steps": [{"action": "rotate", "target": "FUEL_VALVE",
                                         "value": "OPEN", "unit": "deg"}]},
     "E101", '"action"', "rotate does not apply"),
    ("verify-syntax", {**GOOD, "steps": [{"action": "verify", "condition": "LED_ON =="}]},
     "E101", '"condition"', "the verify condition does not parse"),
    ("verify-name", {**GOOD, "steps": [{"action": "verify", "condition": "LED_ONN == OFF"}]},
     "E104", '"condition"', "unknown name 'LED_ONN'"),
    ("verify-value", {**GOOD, "steps": [{"action": "verify", "condition": "load == 5"}]},
     "E105", '"condition"', "load"),
    ("state-name", {**GOOD, "initial_state": {"engin": "RUNNING"}}, "E104", '"engin"',
     "did you mean 'engine'"),
    ("state-value", {**GOOD, "initial_state": {"engine": "FAST"}}, "E105", '"engine"', "FAST"),
]


@pytest.mark.parametrize(("name", "doc", "code", "anchor", "text"), PLAN_ERRORS,
                         ids=[e[0] for e in PLAN_ERRORS])
def test_malformed_plans_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str,
                                doc: Any, code: str, anchor: str, text: str) -> None:
    plan = _write(tmp_path, doc)
    rc, out, err = check(capsys, plan)
    assert rc == 2, (out, err)
    assert "accepted" not in out and "Traceback" not in err
    d = _diag(err)
    assert d["code"] == code and d["file"] == plan
    source = Path(plan).read_text().splitlines() or [""]
    assert anchor in source[int(d["line"]) - 1], err
    assert text in err


def test_missing_plan_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = check(capsys, str(tmp_path / "nope.json"))
    assert rc == 2 and "error[E100]: no such file" in err


def test_device_option_must_agree(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = check(capsys, _write(tmp_path, GOOD), "--device", "engine")
    assert rc == 2 and "error[E102]" in err


@pytest.mark.parametrize(("doc", "code"), [
    ("{", "E100"), ("", "E100"), ({"engin": "RUNNING"}, "E104"),
    ({"format": "device-memory", "control_states": {"load": "MAYBE"}}, "E105"),
    ({"format": "device-memory", "control_states": 3}, "E101"),
])
def test_bad_state_files_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], doc: Any,
                                code: str) -> None:
    state = _write(tmp_path, doc, "state.json")
    rc, out, err = check(capsys, _write(tmp_path, GOOD), "--state", state)
    assert rc == 2 and "accepted" not in out
    d = _diag(err)
    assert d["code"] == code and d["file"] == state


def test_json_format_reports_input_errors_as_json(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = check(capsys, _write(tmp_path, {**GOOD, "device": "x"}), "--format", "json")
    assert rc == 2
    assert json.loads(out)[0]["code"] == "E102"


def test_spec_errors_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan = _write(tmp_path, GOOD)
    rc, _, err = check(capsys, plan, specs=str(tmp_path / "missing"))
    assert rc == 2 and "E002" in err
    bad = tmp_path / "specs"
    bad.mkdir()
    (bad / "g.maco").write_text("device generator {\n  state engine enum {A}\n}\n")
    rc, _, err = check(capsys, plan, specs=str(bad))
    assert rc == 2 and "error[E001]" in err
    (bad / "g.maco").write_text("device generator {\n  state e: bool\n"
                                "  rule r: invariant nothing_here\n}\n")
    rc, _, err = check(capsys, _write(tmp_path, {"device": "generator", "steps": []}),
                       specs=str(bad))
    assert rc == 2 and "error[E010]" in err and "nothing_here" in err


def test_action_model_errors_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "specs"
    spec.mkdir()
    (spec / "t.maco").write_text("device t {\n  state a: enum {P, Q} = P\n  control B: button\n"
                                 "  action press(B) { set a = P  set a = Q }\n}\n")
    plan = _write(tmp_path, {"device": "t", "steps": [{"action": "press", "target": "B"}]})
    rc, out, err = check(capsys, plan, specs=str(spec))
    assert rc == 2 and "error[E066]" in err and "accepted" not in out


def test_internal_errors_exit_3_and_never_accept(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    import macoplanner.checker.verify as verify

    def boom(*a: Any, **k: Any) -> Any:
        raise RuntimeError("injected")

    monkeypatch.setattr(verify, "check", boom)
    rc, out, err = check(capsys, _write(tmp_path, GOOD))
    assert rc == 3
    assert "accepted" not in out
    assert "internal error: RuntimeError: injected" in err
    assert "NOT accepted" in err


def test_cache_is_used_and_invalidated(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "specs"
    spec.mkdir()
    text = (FIXTURES / "generator.maco").read_text()
    (spec / "generator.maco").write_text(text.replace('manual gen "generator.md"',
                                                      f'manual gen "{FIXTURES}/generator.md"'))
    plan = _write(tmp_path, BAD)
    assert check(capsys, plan, specs=str(spec))[0] == 1
    entries = list((tmp_path / "cache").glob("check-*.pickle"))
    assert len(entries) == 1
    assert check(capsys, plan, specs=str(spec))[0] == 1
    # weaken the rule in the spec: the cache must not answer with the old model
    weakened = (spec / "generator.maco").read_text().replace(
        "rule switch_off_load_first_then_press_off = G(press(OFF_BUTTON) -> load == OFF)",
        "rule switch_off_load_first_then_press_off = G(press(OFF_BUTTON) -> true)").replace(
        "transition RUNNING_NO_LOAD -> STOPPED on press(OFF_BUTTON) when load == OFF",
        "transition RUNNING_NO_LOAD, RUNNING_WITH_LOAD -> STOPPED on press(OFF_BUTTON)")
    (spec / "generator.maco").write_text(weakened)
    assert check(capsys, plan, specs=str(spec))[0] == 0
    assert check(capsys, plan, "--no-cache", specs=str(spec))[0] == 0


# ------------------------------------------------------------------ macoplanner test


def test_spec_tests_pass_with_coverage(capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["test", str(FIXTURES)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "generator: 7 tests, 7 passed, 0 failed" in out
    assert "  coverage: 5/5 rules (100.0%)" in out
    assert "coverage: 4/7 rules (57.1%); not exercised: murphy_contact_required_to_run" in out
    assert main(["test", str(FIXTURES), "--coverage-threshold", "60"]) == 1
    assert "[below the threshold of 60%]" in capsys.readouterr().out
    assert main(["test", str(FIXTURES), "--coverage-threshold", "50"]) == 0


def test_spec_tests_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["test", str(FIXTURES / "motor_drive.maco"), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    (dev,) = doc["devices"]
    assert dev["device"] == "motor_drive" and doc["failed"] == 0
    t = next(t for t in dev["tests"] if t["name"] == "fwd_to_rev_without_off")
    assert t["passed"] and t["verdict"] == "rejected"
    assert t["plan"] == ["toggle(DIRECTION, FWD)", "toggle(DIRECTION, REV)"]
    assert dev["coverage"]["percent"] == 100.0


def test_spec_tests_of_an_unknown_device_are_unusable_input(
        capsys: pytest.CaptureFixture[str]) -> None:
    """Selecting no test is never "0 passed": a device the specs lack is exit 2."""
    assert main(["test", str(FIXTURES / "motor_drive.maco"), "--device", "nosuch"]) == 2
    err = capsys.readouterr().err
    assert "no device 'nosuch'" in err and "motor_drive" in err


SPEC_WITH_TESTS = """
device t {
  state a: enum {P, Q} = P
  control B: button
  control C: button
  action press(B) { set a = Q }
  rule no_q: invariant a == P
  safety no_c: when a == Q forbid press(C)
  test wrong_expectation { steps { press(B) } expect accepted }
  test wrong_step { steps { press(B) } expect rejected { no_q at 2 } }
  test right { steps { press(B) } expect rejected { no_q at 1 } }
  test extra { steps { press(B) press(C) } expect rejected { no_c at 2 } }
}
"""


def test_failing_spec_tests_exit_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "t.maco"
    f.write_text(SPEC_WITH_TESTS)
    assert main(["test", str(f)]) == 1
    out = capsys.readouterr().out
    assert "  FAIL wrong_expectation: expected accepted, got rejected" in out
    assert "       reported: ltl no_q at 1: the plan ends with a == Q" in out
    assert "  FAIL wrong_step: expected rejected, got rejected" in out
    assert "       missing: no_q at 2" in out
    assert "  PASS right" in out
    assert "  PASS extra" in out and "       also reported: ltl no_q at 1" in out


def test_spec_test_errors_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "t.maco"
    f.write_text(SPEC_WITH_TESTS.replace("test right { steps { press(B) }",
                                         "test right { steps { press(NOPE) }"))
    assert main(["test", str(f)]) == 2
    assert "ERROR right: unknown control 'NOPE'" in capsys.readouterr().out
    f.write_text("device t {\n  state a enum\n}\n")
    assert main(["test", str(f)]) == 2
