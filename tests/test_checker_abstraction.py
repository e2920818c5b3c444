"""Abs(): state documents and device memory → x0; unknown values fail closed."""

from __future__ import annotations

import pytest

from checker_support import compiled, rules_at, run, step
from macoplanner.compiler.semantics.abstraction import CONFIDENCE_FLOOR, STALE_AFTER_S, abstract
from macoplanner.compiler.semantics.plans import InputError
from macoplanner.compiler.semantics.values import UNKNOWN


def _x0(name: str, initial=None, doc=None, now=None) -> dict:
    cd = compiled(name)
    a = abstract(cd, initial, doc, now=now)
    return {s.name: v for s, v in zip(cd.symbols.slots, a.values, strict=True)}


def _codes(e: pytest.ExceptionInfo) -> list[str]:
    return [i.code for i in e.value.issues]


def test_defaults_fill_what_is_missing() -> None:
    x = _x0("generator", {"engine": "RUNNING"})
    assert x["engine"] == "RUNNING"
    assert x["load"] == "OFF" and x["battery"] == "ON" and x["unloaded_run_s"] == 0.0
    assert x["FUEL_VALVE"] == "OPEN"  # implicit state of an unbound switch, its `default`


def test_a_state_document_overrides_the_plan() -> None:
    x = _x0("generator", {"engine": "RUNNING", "load": "ON"}, {"load": "OFF"})
    assert (x["engine"], x["load"]) == ("RUNNING", "OFF")
    x = _x0("generator", {}, {"state": {"LOAD_SWITCH": "ON", "unloaded_run_s": "2 min"}})
    assert x["load"] == "ON" and x["unloaded_run_s"] == 120.0


def test_null_is_unknown() -> None:
    assert _x0("generator", {}, {"load": None})["load"] is UNKNOWN


def test_device_memory_slots_modes_and_parameters() -> None:
    mem = {"format": "device-memory",
           "mode": "RUNNING_WITH_LOAD", "control_states": {"BATTERY_SWITCH": "ON"},
           "timestamp": 100.0, "now": 101.0, "confidence": 0.9}
    x = _x0("generator", {}, mem)
    assert (x["engine"], x["load"], x["battery"]) == ("RUNNING", "ON", "ON")
    x = _x0("motor_drive", {}, {"format": "device-memory",
                                "parameters": {"speed_setpoint": "25 Hz"},
                                "control_states": {"DIRECTION": "FWD"}})
    assert x["speed_hz"] == 25.0 and x["direction"] == "FWD"


def test_stale_and_low_confidence_slots_become_unknown() -> None:
    cd = compiled("generator")
    mem = {"format": "device-memory",
           "control_states": {"LOAD_SWITCH": "ON", "engine": "RUNNING", "battery": "ON"},
           "timestamp": {"LOAD_SWITCH": 90.0, "engine": 99.0, "battery": 99.5},
           "confidence": {"battery": CONFIDENCE_FLOOR - 0.01}, "now": 100.0}
    a = abstract(cd, {}, mem)
    x = dict(zip(cd.symbols.state_names(), a.values, strict=True))
    assert x["load"] is UNKNOWN
    assert x["engine"] == "RUNNING"
    assert x["battery"] is UNKNOWN
    assert a.reasons["load"] == "stale: the reading is 10.0 s old"
    assert a.reasons["battery"] == "confidence 0.49 is below 0.5"
    # exactly at the limit is still fresh; a global timestamp and `now` given by the caller
    fresh = abstract(cd, {}, {"format": "device-memory",
                              "control_states": {"load": "ON"}, "timestamp": 0.0},
                     now=STALE_AFTER_S)
    assert fresh.values[cd.symbols.slot_index["load"]] == "ON"
    stale = abstract(cd, {}, {"format": "device-memory",
                              "control_states": {"load": "ON"}, "timestamp": 0.0},
                     now=STALE_AFTER_S + 0.1)
    assert stale.values[cd.symbols.slot_index["load"]] is UNKNOWN


def test_failed_verification_makes_a_slot_unknown() -> None:
    x = _x0("generator", {}, {"format": "device-memory", "control_states": {"load": "OFF"},
                              "verification_status": {"load": False}})
    assert x["load"] is UNKNOWN


def test_led_observation_fixes_or_contradicts_the_state() -> None:
    assert _x0("generator", {}, {"LED_AC_OK": "ON"})["voltage_ok"] is True
    assert _x0("generator", {}, {"LED_ON": "ON"})["engine"] == "RUNNING"
    with pytest.raises(InputError) as e:
        _x0("generator", {}, {"LED_ON": "ON", "engine": "STOPPED"})
    assert _codes(e) == ["E105"]


def test_recorded_mode_that_contradicts_given_values_is_an_error() -> None:
    with pytest.raises(InputError) as e:
        _x0("generator", {}, {"format": "device-memory",
                              "mode": "STOPPED", "control_states": {"engine": "RUNNING"}})
    assert _codes(e) == ["E105"]
    with pytest.raises(InputError) as e:
        _x0("generator", {}, {"format": "device-memory", "mode": "STOPED"})
    assert _codes(e) == ["E104"]
    assert e.value.issues[0].help == "did you mean 'STOPPED'?"


@pytest.mark.parametrize(("doc", "code"), [
    ({"lod": "ON"}, "E104"),
    ({"load": "MAYBE"}, "E105"),
    ({"voltage_ok": "yes"}, "E105"),
    ({"unloaded_run_s": "5 mm"}, "E105"),
    ({"unloaded_run_s": 1e9}, "E105"),
    ({"unloaded_run_s": {"x": 1}}, "E105"),
    ({"format": "device-memory", "control_states": {}, "colour": 1}, "E101"),
    ({"format": "device-memory", "device": "laser", "control_states": {}}, "E102"),
])
def test_bad_state_documents(doc: dict, code: str) -> None:
    with pytest.raises(InputError) as e:
        _x0("generator", {}, doc)
    assert code in _codes(e)


# ------------------------------------------------------------------ fail-closed


def test_unknown_precondition_fails_closed() -> None:
    r = run("generator", [step("press", "OFF_BUTTON")], {}, {"engine": None})
    f = r.findings[0]
    assert (f.kind, f.step) == ("precondition", 1)
    assert f.message.endswith("which cannot be checked: engine (given as null) is unknown")
    assert f.unknown == ("engine",)
    assert not r.accepted


def test_unknown_value_in_a_rule_fails_closed_with_the_reason() -> None:
    mem = {"format": "device-memory", "control_states": {"engine": "RUNNING", "LOAD_SWITCH": "OFF"},
           "timestamp": {"LOAD_SWITCH": 0.0, "engine": 9.0}, "now": 10.0}
    r = run("generator", [step("press", "OFF_BUTTON")], {}, mem)
    f = next(f for f in r.findings if f.rule == "switch_off_load_first_then_press_off")
    assert f.step == 1
    assert f.message == ("switch_off_load_first_then_press_off cannot be shown to hold: load "
                         "(stale: the reading is 10.0 s old) is unknown (at press(OFF_BUTTON))")
    fsm = next(x for x in r.findings if x.kind == "fsm")
    assert fsm.message == (
        "mode change RUNNING_WITH_LOAD → STOPPED by press(OFF_BUTTON) is not in the table of "
        "generator_modes, which cannot be ruled out: load (stale: the reading is 10.0 s old) "
        "is unknown")


def test_unknown_values_that_nothing_depends_on_do_not_reject() -> None:
    r = run("generator", [step("toggle", "FUEL_VALVE", "CLOSED")], {"engine": "RUNNING"},
            {"high_ambient_temp": None})
    assert r.accepted, r.findings
    # Kleene: engine == STOPPED holds, so the unknown load cannot matter to the FSM
    r = run("generator", [step("move_to", "LED_ON")], {}, {"load": None})
    assert r.accepted, r.findings


def test_unknown_safety_trigger_fails_closed() -> None:
    r = run("generator", [step("toggle", "BATTERY_SWITCH", "OFF")], {}, {"engine": None})
    assert ("safety", "battery_stays_on", 1) in rules_at(r)


def test_unknown_verify_fails_closed() -> None:
    r = run("generator", [step("verify", condition="LED_AC_OK == ON")], {},
            {"voltage_ok": None})
    f = r.findings[0]
    assert (f.kind, f.step) == ("verify", 1)
    assert f.message.endswith("cannot be confirmed: voltage_ok (given as null) is unknown")


def test_an_auto_that_may_fire_on_an_unknown_value_is_judged() -> None:
    # found by test_unknown_values_fail_closed: if the unknown engine was CRANKING, rpm 3000
    # makes crank_success fire and CRANKING → RUNNING_WITH_LOAD is not in engine_modes
    r = run("engine", [step("move_to", "START_BTN")], {"load": "ON", "rpm": 3000},
            {"engine": None})
    assert not r.accepted
    f = r.findings[0]
    assert (f.kind, f.rule) == ("fsm", "engine_modes")
    assert "cannot be ruled out: engine (given as null) is unknown" in f.message
    assert run("engine", [step("move_to", "START_BTN")], {"load": "ON", "rpm": 0},
               {"engine": None}).accepted


def test_an_effect_can_make_an_unknown_value_known_again() -> None:
    r = run("generator", [step("toggle", "LOAD_SWITCH", "OFF"), step("press", "OFF_BUTTON")],
            {"engine": "RUNNING"}, {"load": None})
    assert r.accepted, r.findings
