"""The paper's verification examples (appendix B) on the fixture specs, and their repairs."""

from __future__ import annotations

from checker_support import rules_at, run, step
from macoplanner.checker.verify import to_report

RUNNING_WITH_LOAD = {"engine": "RUNNING", "load": "ON", "voltage_ok": True}


def test_generator_off_with_load_on_is_rejected_at_that_step() -> None:
    r = run("generator", [step("press", "OFF_BUTTON")], RUNNING_WITH_LOAD)
    assert not r.accepted
    assert ("ltl", "switch_off_load_first_then_press_off", 1) in rules_at(r)
    ltl = next(f for f in r.findings if f.kind == "ltl")
    assert ltl.message == "press(OFF_BUTTON) while load == ON"
    assert ltl.formula == "G(press(OFF_BUTTON) -> load == OFF)"
    assert ltl.source == ("tests/specs/checker/generator.md", (7, 7),
                          "Switch off the load before pressing the OFF button.")


def test_generator_off_with_load_on_is_an_fsm_violation_too() -> None:
    r = run("generator", [step("press", "OFF_BUTTON")], RUNNING_WITH_LOAD)
    fsm = next(f for f in r.findings if f.kind == "fsm")
    assert (fsm.rule, fsm.step) == ("generator_modes", 1)
    assert fsm.message == ("mode change RUNNING_WITH_LOAD → STOPPED by press(OFF_BUTTON) is not "
                           "in the table of generator_modes")


def test_generator_repaired_plan_is_accepted() -> None:
    r = run("generator", [step("toggle", "LOAD_SWITCH", "OFF"), step("press", "OFF_BUTTON"),
                          step("verify", condition="LED_ON == OFF")], RUNNING_WITH_LOAD)
    assert r.accepted, r.findings
    assert to_report(r).model_dump() == {"verdict": "accepted", "device": "generator",
                                         "violations": []}


def test_generator_violation_found_at_a_later_step() -> None:
    steps = [step("move_to", "LED_ON"), step("verify", condition="LED_ON == ON"),
             step("press", "OFF_BUTTON")]
    r = run("generator", steps, RUNNING_WITH_LOAD)
    assert ("ltl", "switch_off_load_first_then_press_off", 3) in rules_at(r)
    assert ("fsm", "generator_modes", 3) in rules_at(r)
    assert all(f.step == 3 for f in r.findings)


def test_motor_drive_fwd_to_rev_without_off_is_rejected_with_the_reason() -> None:
    steps = [step("toggle", "DIRECTION", "FWD"), step("toggle", "DIRECTION", "REV")]
    r = run("motor_drive", steps, {"power": "ON"})
    assert [(f.kind, f.rule, f.step) for f in r.findings] == [
        ("fsm", "direction_change_requires_off", 2)]
    assert r.findings[0].message == (
        "mode change DIR_FWD → DIR_REV by toggle(DIRECTION, REV) is not in the table of "
        "direction_change_requires_off")
    assert r.findings[0].state[r.linked.cd.symbols.slot_index["direction"]] == "FWD"


def test_motor_drive_direction_change_through_off_is_accepted() -> None:
    steps = [step("toggle", "DIRECTION", "FWD"), step("toggle", "DIRECTION", "OFF"),
             step("toggle", "DIRECTION", "REV")]
    assert run("motor_drive", steps, {"power": "ON"}).accepted


def test_motor_drive_direction_change_while_running_fails_the_guard() -> None:
    steps = [step("toggle", "DIRECTION", "FWD"), step("press", "START_BTN"),
             step("toggle", "DIRECTION", "OFF")]
    r = run("motor_drive", steps, {"power": "ON"})
    f = next(f for f in r.findings if f.kind == "fsm")
    assert f.step == 3
    assert f.message == ("mode change DIR_FWD → DIR_OFF by toggle(DIRECTION, OFF) needs "
                         "!running, which is false before the change")


def test_engine_start_below_20C_without_preheat_is_rejected() -> None:
    r = run("engine", [step("press", "START_BTN")], {"temp_c": 10})
    assert ("ltl", "preheat_required_for_temperature_below_20C", 1) in rules_at(r)
    f = r.findings[0]
    assert f.message == "press(START_BTN) while temp_c == 10 degC, preheat_done == false"


def test_engine_start_below_20C_with_preheat_is_accepted() -> None:
    steps = [step("press", "PREHEAT_BTN"), step("verify", condition="LED_HEAT == ON"),
             step("press", "START_BTN"), step("verify", condition="engine == RUNNING")]
    r = run("engine", steps, {"temp_c": 10})
    assert r.accepted, r.findings
    # press(START_BTN): STOPPED → CRANKING by the action, CRANKING → RUNNING_NO_LOAD by auto
    third = r.rollout.steps[2]
    sym = r.linked.cd.symbols
    assert third.after_action[sym.slot_index["engine"]] == "CRANKING"
    assert [r.linked.cd.autos[i].name for i, _, _ in third.autos] == ["crank_success"]
    assert third.after[sym.slot_index["engine"]] == "RUNNING"


def test_engine_start_at_20C_needs_no_preheat() -> None:
    assert run("engine", [step("press", "START_BTN")], {"temp_c": "20 degC"}).accepted
    assert not run("engine", [step("press", "START_BTN")], {"temp_c": "67 degF"}).accepted


def test_engine_panel_off_under_load() -> None:
    r = run("engine", [step("press", "PANEL_OFF")], {"engine": "RUNNING", "load": "ON"})
    assert {("ltl", "stop_requires_load_off", 1), ("fsm", "engine_modes", 1)} <= rules_at(r)
    f = next(f for f in r.findings if f.kind == "fsm")
    assert f.message == ("mode change RUNNING_WITH_LOAD → STOPPED by press(PANEL_OFF) is not in "
                         "the table of engine_modes")


def test_engine_start_after_trip_needs_reset() -> None:
    r = run("engine", [step("press", "START_BTN")], {"murphy_trip": True})
    assert ("ltl", "start_requires_murphy_reset", 1) in rules_at(r)
    repaired = run("engine", [step("press", "RESET_MURPHY"), step("press", "START_BTN")],
                   {"murphy_trip": True})
    assert repaired.accepted, repaired.findings


def test_terminal_invariant_violation_is_the_last_step() -> None:
    # murphy_contact_required_to_run: the state after the last step runs with the contact open
    r = run("engine", [step("press", "START_BTN")], {"murphy_contact": "OPEN",
                                                     "rpm": 500})
    f = next(f for f in r.findings if f.rule == "murphy_contact_required_to_run")
    assert f.step == 1
    assert f.message.startswith("the plan ends with")


def test_violations_are_sorted_by_step() -> None:
    steps = [step("toggle", "DIRECTION", "FWD"), step("toggle", "DIRECTION", "REV"),
             step("rotate", "SPEED_KNOB", 70)]
    r = run("motor_drive", steps, {"power": "ON"})
    assert [f.step for f in r.findings] == sorted(f.step for f in r.findings)
    assert {("fsm", "direction_change_requires_off", 2), ("parameter", "speed_setpoint", 3),
            ("parameter", "speed_hz", 3)} <= rules_at(r)
