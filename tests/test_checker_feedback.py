"""The repair prompt (paper appendix A): deterministic text, checked against golden files."""

from __future__ import annotations

from checker_support import FIXTURES, ir, verifier
from macoplanner.checker.feedback import fix_hint, repair_prompt, step_line
from macoplanner.ir_schema.plan import Plan

GOLDEN = FIXTURES / "golden"

GENERATOR = Plan.model_validate({
    "device": "generator",
    "initial_state": {"engine": "RUNNING", "load": "ON", "voltage_ok": True},
    "steps": [{"action": "move_to", "target": "OFF_BUTTON"},
              {"action": "press", "target": "OFF_BUTTON"}]})
MOTOR = Plan.model_validate({
    "device": "motor_drive", "initial_state": {"power": "ON"},
    "steps": [{"action": "toggle", "target": "DIRECTION", "value": "FWD"},
              {"action": "toggle", "target": "DIRECTION", "value": "REV"},
              {"action": "rotate", "target": "SPEED_KNOB", "value": 55, "unit": "Hz"},
              {"action": "press", "target": "START_BTN"},
              {"action": "press", "target": "JOG_BTN"}]})


def test_generator_prompt_matches_golden() -> None:
    report = verifier("generator").check_plan(GENERATOR)
    text = repair_prompt(report, GENERATOR, ir("generator"), goal="Stop the generator safely",
                         evidence=["TG-03 Stop the generator"])
    assert text == (GOLDEN / "repair_generator.txt").read_text(encoding="utf-8")


def test_motor_drive_prompt_matches_golden() -> None:
    report = verifier("motor_drive").check_plan(MOTOR)
    text = repair_prompt(report, MOTOR, ir("motor_drive"))
    assert text == (GOLDEN / "repair_motor_drive.txt").read_text(encoding="utf-8")


def test_prompt_is_deterministic() -> None:
    a = repair_prompt(verifier("motor_drive").check_plan(MOTOR), MOTOR, ir("motor_drive"))
    b = repair_prompt(verifier("motor_drive").check_plan(MOTOR), MOTOR, ir("motor_drive"))
    assert a == b


def test_fix_hints_by_kind() -> None:
    plan = Plan.model_validate({"device": "motor_drive",
                                "steps": [{"action": "press", "target": "START_BTN"}]})
    report = verifier("motor_drive").check_plan(plan)
    hints = {v.kind: fix_hint(v, ir("motor_drive"), 1) for v in report.violations}
    assert hints["precondition"] == ("insert a prerequisite step before step 1 that makes "
                                     "power == ON true, or remove step 1 if it is not needed")
    assert hints["ltl"] == ("insert a prerequisite step before step 1 that makes LED_READY == ON "
                            "true, or remove step 1")
    plan = Plan.model_validate({"device": "engine", "initial_state": {"murphy_trip": True},
                                "steps": [{"action": "press", "target": "START_BTN"}]})
    report = verifier("engine").check_plan(plan)
    v = next(v for v in report.violations if v.rule == "start_requires_murphy_reset")
    assert fix_hint(v, ir("engine"), 1) == ("remove step 1, or insert a step before it that "
                                           "makes murphy_trip false")


def test_step_lines_use_the_paper_format() -> None:
    assert step_line(3, MOTOR.steps[2]) == "Step3: rotate, SPEED_KNOB, 55, Hz"
    assert step_line(1, {"action": "verify", "condition": "LED_ON == OFF"}) == (
        "Step1: verify, LED_ON == OFF")
