"""The paper's examples against the shipped device specs in specs/ (the paper's rule ids)."""

from __future__ import annotations

from checker_support import SHIPPED, rules_at, run, step


def _needs(name: str) -> None:
    assert (SHIPPED / f"{name}.maco").exists(), f"the shipped spec specs/{name}.maco is missing"


def test_generator_off_with_load_on() -> None:
    _needs("generator")
    state = {"engine": "RUNNING", "load": "ON", "voltage_ok": True}
    r = run("generator", [step("press", "OFF_BUTTON")], state, folder=SHIPPED)
    assert ("ltl", "switch_off_load_first_then_press_off", 1) in rules_at(r)
    assert ("fsm", "generator_modes", 1) in rules_at(r)
    fsm = next(f for f in r.findings if f.kind == "fsm")
    assert fsm.message == ("mode change RUNNING_WITH_LOAD → STOPPED by press(OFF_BUTTON) is not "
                           "in the table of generator_modes")
    repaired = run("generator", [step("toggle", "LOAD_SWITCH", "OFF"), step("press", "OFF_BUTTON"),
                                 step("verify", condition="LED_ON == OFF")], state, folder=SHIPPED)
    assert repaired.accepted, repaired.findings


# The facts declared without a default that these plans need, confirmed.
MOTOR_ON = {"power": "ON", "guard_fitted": True, "enclosure_closed": True}
COLD = {"temp_c": 10, "area_clear": True}


def test_motor_drive_direction_change_without_off() -> None:
    _needs("motor_drive")
    r = run("motor_drive", [step("toggle", "DIRECTION", "FWD"), step("toggle", "DIRECTION", "REV")],
            MOTOR_ON, folder=SHIPPED)
    assert ("fsm", "direction_change_requires_off", 2) in rules_at(r)
    assert all(f.step == 2 for f in r.findings)
    f = next(f for f in r.findings if f.rule == "direction_change_requires_off")
    assert f.message == ("mode change DIR_FWD → DIR_REV by toggle(DIRECTION, REV) is not in the "
                         "table of direction_change_requires_off")
    repaired = run("motor_drive", [step("toggle", "DIRECTION", "FWD"),
                                   step("toggle", "DIRECTION", "OFF"), step("wait", seconds=1),
                                   step("toggle", "DIRECTION", "REV")],
                   MOTOR_ON, folder=SHIPPED)
    assert repaired.accepted, repaired.findings


def test_engine_cold_start_without_preheat() -> None:
    _needs("engine")
    r = run("engine", [step("press", "START_BTN")], COLD, folder=SHIPPED)
    assert not r.accepted
    assert {f.step for f in r.findings} == {1}
    assert ("ltl", "start_requires_preheat_in_cold", 1) in rules_at(r)
    repaired = run("engine", [step("press", "PREHEAT_BTN"), step("wait", seconds=30),
                              step("press", "START_BTN")], COLD, folder=SHIPPED)
    assert repaired.accepted, repaired.findings
