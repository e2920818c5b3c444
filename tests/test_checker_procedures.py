"""Procedures instantiated from a state, and the spec-test runner."""

from __future__ import annotations

from pathlib import Path

from checker_support import compile_text, compiled, ir
from macoplanner.checker.testrun import run_device
from macoplanner.compiler.semantics.abstraction import abstract
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.procedures import instantiate
from macoplanner.grammar.loader import load_spec


def texts(name: str, proc: str, initial: dict) -> tuple[list[str], list[str], str | None]:
    cd = compiled(name)
    ld = LinkedDevice(cd)
    inst = instantiate(ld, ir(name), proc, abstract(cd, initial).values)
    return [a.text(cd.symbols) for a in inst.actions], inst.problems, inst.ended_by


def test_conditional_steps_follow_the_state_reached() -> None:
    running = {"engine": "RUNNING", "load": "ON", "voltage_ok": True}
    acts, problems, ended = texts("generator", "TG_03", running)
    assert acts == ["toggle(LOAD_SWITCH, OFF)", "press(OFF_BUTTON)", "verify(LED_ON == OFF)"]
    assert problems == [] and ended is None
    acts, _, _ = texts("generator", "TG_03", {**running, "high_ambient_temp": True})
    assert acts == ["toggle(LOAD_SWITCH, OFF)", "wait(300 s)", "press(OFF_BUTTON)",
                    "verify(LED_ON == OFF)"]


def test_procedure_conditions_are_checked_on_the_prediction() -> None:
    acts, problems, ended = texts("generator", "TG_03", {})
    assert problems[0] == "TG_03: pre engine == RUNNING does not hold at the start"
    assert acts == ["toggle(LOAD_SWITCH, OFF)", "press(OFF_BUTTON)"]
    assert ended == "TG_03 step 3: a precondition of the action fails"


BRANCHES = """
device toy {
  state n: number [0, 100] = 0
  state a: enum {P, Q} = P
  control B: button
  control C: button
  action press(B) { set n += 1 }
  action press(C) { set a = Q }
  procedure LOOP "count to three" {
    step 1: press(B) guard n < 3 then goto 1
    step 2: press(C) guard a == Q then run OTHER
    step 3: press(B)
  }
  procedure OTHER "abort at once" {
    step 1: press(B) guard true then abort
  }
}
"""


def test_guards_goto_run_and_abort(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, BRANCHES)
    device = load_spec([str(tmp_path / "toy.maco")]).spec.device("toy")
    inst = instantiate(LinkedDevice(cd), device, "LOOP", list(cd.defaults))
    assert [a.text(cd.symbols) for a in inst.actions] == [
        "press(B)", "press(B)", "press(B)", "press(C)", "press(B)"]
    assert inst.ended_by == "OTHER step 1: guard true holds, abort"


def test_spec_tests_and_coverage_on_the_fixtures() -> None:
    for name in ("generator", "engine", "motor_drive"):
        run = run_device(LinkedDevice(compiled(name)), ir(name))
        assert all(o.passed for o in run.outcomes), [(o.name, o.missing, o.error)
                                                     for o in run.outcomes if not o.passed]
    run = run_device(LinkedDevice(compiled("engine")), ir("engine"))
    assert run.covered == ["preheat_required_for_temperature_below_20C",
                           "start_requires_murphy_reset", "stop_requires_load_off",
                           "engine_modes"]
    assert round(run.coverage, 1) == 57.1
