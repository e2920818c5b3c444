"""The rollout f̂ and the trace labeling, as docs/spec-language.md defines them."""

from __future__ import annotations

from pathlib import Path

import pytest

from checker_support import compile_text, rules_at, run, run_compiled, step
from macoplanner.checker.temporal import positions
from macoplanner.compiler.semantics.conditions import NO_ACTION
from macoplanner.compiler.semantics.rollout import SpecModelError

RUNNING = {"engine": "RUNNING", "voltage_ok": True}


def _atoms(r, letter: int) -> set[str]:
    return {a.text for k, a in enumerate(r.linked.cd.atoms) if (letter >> k) & 1}


# ------------------------------------------------------------------ labeling


def test_action_is_labelled_with_its_pre_action_state() -> None:
    # switching the load off right after pressing OFF is too late: the rule reads the state
    # immediately before the press
    late = run("generator", [step("press", "OFF_BUTTON"), step("toggle", "LOAD_SWITCH", "OFF")],
               {**RUNNING, "load": "ON"})
    assert ("ltl", "switch_off_load_first_then_press_off", 1) in rules_at(late)
    first = _atoms(late, late.rollout.labels[0])
    assert "press(OFF_BUTTON)" in first and "load == OFF" not in first
    early = run("generator", [step("toggle", "LOAD_SWITCH", "OFF"), step("press", "OFF_BUTTON")],
                {**RUNNING, "load": "ON"})
    assert early.accepted, early.findings
    second = _atoms(early, early.rollout.labels[1])
    assert {"press(OFF_BUTTON)", "load == OFF"} <= second


def test_terminal_position_has_state_atoms_only() -> None:
    r = run("generator", [step("press", "OFF_BUTTON")], {**RUNNING, "load": "OFF"})
    view = r.linked.view(False)
    letters = positions(view, r.rollout)
    assert len(letters) == 2
    terminal = _atoms(r, letters[-1])
    assert "press(OFF_BUTTON)" not in terminal
    assert "load == OFF" in terminal
    assert terminal == _atoms(r, view.label(r.rollout.final, NO_ACTION))


def test_wildcard_action_atoms_match() -> None:
    r = run("motor_drive", [step("toggle", "SOURCE_SELECT", "VFD")],
            {"power": "ON", "running": True})
    assert ("safety", "source_change_only_when_stopped", 1) in rules_at(r)
    assert run("motor_drive", [step("toggle", "SOURCE_SELECT", "VFD")], {"power": "ON"}).accepted


# ------------------------------------------------------------------ effects


def test_wait_adds_seconds_only_when_its_condition_holds() -> None:
    r = run("generator", [step("toggle", "LOAD_SWITCH", "OFF"), step("wait", seconds=300),
                          step("press", "OFF_BUTTON")],
            {**RUNNING, "load": "ON", "high_prior_load": True})
    assert r.accepted, r.findings
    sym = r.linked.cd.symbols
    assert r.rollout.steps[1].after[sym.slot_index["unloaded_run_s"]] == 300.0
    short = run("generator", [step("toggle", "LOAD_SWITCH", "OFF"), step("wait", seconds=299),
                              step("press", "OFF_BUTTON")],
                {**RUNNING, "load": "ON", "high_prior_load": True})
    assert ("ltl", "cooldown_before_off", 3) in rules_at(short)
    loaded = run("generator", [step("wait", seconds=300)], {**RUNNING, "load": "ON"})
    assert loaded.rollout.final[sym.slot_index["unloaded_run_s"]] == 0.0


def test_toggle_sets_the_implicit_state_of_an_unbound_control() -> None:
    r = run("generator", [step("toggle", "FUEL_VALVE", "CLOSED"),
                          step("verify", condition="FUEL_VALVE == CLOSED")])
    assert r.accepted, r.findings
    assert not run("generator", [step("verify", condition="FUEL_VALVE == CLOSED")]).accepted


def test_rotate_converts_units_to_the_setting() -> None:
    r = run("motor_drive", [step("rotate", "SPEED_KNOB", 0.03, unit="kHz"),
                            step("verify", condition="speed_hz == 30 Hz")], {"power": "ON"})
    assert r.accepted, r.findings
    r = run("motor_drive", [step("rotate", "SPEED_KNOB", "0.04 kHz")], {"power": "ON"})
    assert r.accepted, r.findings


def test_parameter_tolerance() -> None:
    ok = run("motor_drive", [step("rotate", "SPEED_KNOB", 50.4)], {"power": "ON"})
    assert ok.accepted, ok.findings
    bad = run("motor_drive", [step("rotate", "SPEED_KNOB", 50.6)], {"power": "ON"})
    assert rules_at(bad) == {("parameter", "speed_setpoint", 1)}
    assert bad.findings[0].message == ("rotate(SPEED_KNOB, 50.6 Hz) gives speed_hz = 50.6 Hz, "
                                       "outside parameter speed_setpoint: [5, 50] Hz tolerance "
                                       "0.5 Hz")
    low = run("motor_drive", [step("rotate", "SPEED_KNOB", 4)], {"power": "ON"})
    assert rules_at(low) == {("parameter", "speed_setpoint", 1)}


def test_rollout_stops_at_the_first_failing_precondition() -> None:
    steps = [step("press", "START_BTN"), step("toggle", "DIRECTION", "FWD"),
             step("toggle", "DIRECTION", "REV")]
    r = run("motor_drive", steps)
    assert r.rollout.stopped == 1
    assert not r.rollout.steps
    kinds = rules_at(r)
    assert ("precondition", "precondition:press(START_BTN)", 1) in kinds
    assert all(f.step == 1 for f in r.findings)  # nothing after the stop is judged
    msg = next(f.message for f in r.findings if f.kind == "precondition")
    assert msg == ("press(START_BTN) requires power == ON: the drive has no power "
                   "(now power == OFF)")


TOY = """
device toy {
  manual m "toy.md"
  state a: enum {A0, A1, A2} = A0 @m:1
  state n: number s [0, 100] = 0 s @m:1
  state flag: bool = false @m:1
  state estop: bool = false @m:1
  control B: button @m:1
  control C: button @m:1
  control K: knob [0, 10] V { bind volts } @m:2
  state volts: number mV [0, 20000] = 0 mV @m:2
  control SEL: selector {LOW, HIGH} @m:2
  control STOP: estop { rotation 0 .. 45 deg } @m:2
  action press(B) { set a = A1 } @m:1
  action press(C) { set a = A1  set a = A2 } @m:1
  action rotate(K, *) { requires $value <= 8000 mV else "too much" @m:2 } @m:2
  action rotate(STOP, 45 deg) { set estop = false } @m:2
  action press(STOP) { set estop = true } @m:2
  action wait { set n += $seconds } @m:1
  auto step_up when a == A1 & !flag { set flag = true } @m:1
  auto to_z when flag & a == A1 { set a = A2 } @m:1
  safety no_input_during_estop: when estop forbid press(any button), rotate(K, *) @m:3
  rule after_b: after press(B) eventually a == A1 @m:3
}
"""


def test_autos_fire_to_a_fixpoint_in_spec_order(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, TOY)
    r = run_compiled(cd, [step("press", "B")])
    st = r.rollout.steps[0]
    assert [cd.autos[i].name for i, _, _ in st.autos] == ["step_up", "to_z"]
    assert st.after[cd.symbols.slot_index["a"]] == "A2"
    # an eventuality still open at the end is reported at the last step
    assert ("ltl", "after_b", 1) in rules_at(r)
    assert next(f for f in r.findings if f.rule == "after_b").message.startswith(
        "the plan ends before the rule is satisfied")


def test_conflicting_simultaneous_effects_are_a_spec_error(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, TOY)
    with pytest.raises(SpecModelError, match="two different values"):
        run_compiled(cd, [step("press", "C")])


def test_auto_cycle_is_a_spec_error(tmp_path: Path) -> None:
    text = TOY.replace("auto to_z when flag & a == A1 { set a = A2 } @m:1",
                       "auto flip when flag { set flag = false } @m:1")
    cd = compile_text(tmp_path, text)
    with pytest.raises(SpecModelError, match="fixpoint"):
        run_compiled(cd, [step("press", "B")])


def test_value_argument_is_converted_to_the_setting_unit(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, TOY)
    ok = run_compiled(cd, [step("rotate", "K", 8)])  # 8 V = 8000 mV
    assert ok.accepted, ok.findings
    assert ok.rollout.final[cd.symbols.slot_index["volts"]] == 8000.0
    bad = run_compiled(cd, [step("rotate", "K", 9)])
    assert rules_at(bad) == {("precondition", "precondition:rotate(K, *)", 1)}


def test_any_kind_and_wildcard_patterns(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, TOY)
    r = run_compiled(cd, [step("press", "STOP"), step("press", "B")])
    assert ("safety", "no_input_during_estop", 2) in rules_at(r)
    r = run_compiled(cd, [step("press", "STOP"), step("rotate", "K", 1)])
    assert ("safety", "no_input_during_estop", 2) in rules_at(r)
    # an e-stop is no button: pressing it again is allowed; twisting it releases it
    r = run_compiled(cd, [step("press", "STOP"), step("press", "STOP"),
                          step("rotate", "STOP", 45, unit="deg"), step("press", "B")])
    assert ("safety", "no_input_during_estop", 4) not in rules_at(r)
    assert not any(f.kind == "safety" and f.step in (2, 3) for f in r.findings)


def test_selector_rotates_to_a_named_position(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, TOY)
    r = run_compiled(cd, [step("rotate", "SEL", "HIGH"), step("verify", condition="SEL == HIGH")])
    assert r.accepted, r.findings


def test_wait_seconds_accumulate_with_minutes(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, TOY)
    r = run_compiled(cd, [step("wait", seconds=30), step("wait", seconds=30),
                          step("verify", condition="n == 1 min")])
    assert r.accepted, r.findings
    r = run_compiled(cd, [step("wait", seconds=101)])
    assert rules_at(r) == {("parameter", "n", 1)}


def test_verify_reports_the_predicted_values() -> None:
    r = run("generator", [step("press", "ON_BUTTON"), step("verify", condition="LED_ON == OFF")])
    f = r.findings[0]
    assert (f.kind, f.rule, f.step) == ("verify", "verify:LED_ON == OFF", 2)
    assert f.message == "verify(LED_ON == OFF) fails in the predicted state (engine == RUNNING)"


def test_empty_plan_is_judged_on_its_initial_state() -> None:
    assert run("generator", []).accepted
    r = run("engine", [], {"engine": "RUNNING", "murphy_contact": "OPEN"})
    assert rules_at(r) == {("ltl", "murphy_contact_required_to_run", 0)}
    assert r.findings[0].message == "the plan ends with engine == RUNNING, murphy_contact == OPEN"


def test_an_angle_on_a_positional_control_is_the_position_it_points_at(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, """
device toy {
  state a: enum {OFF, ON} = OFF
  state b: bool = false
  control SW: switch {OFF, ON} { positions OFF at 0, ON at 90 deg  bind a  rotation 0 .. 90 deg }
  action toggle(SW, ON) { set b = true }
}
""")
    r = run_compiled(cd, [step("rotate", "SW", "1.5707963267949 rad"),
                          step("verify", condition="a == ON & b")])
    assert r.accepted, r.findings
    assert r.rollout.steps[0].plan.text == "rotate(SW, ON)"
    r = run_compiled(cd, [step("rotate", "SW", 30, unit="deg")])
    assert rules_at(r) == {("parameter", "detent:SW", 1)}
    assert r.rollout.stopped == 1
