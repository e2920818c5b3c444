"""Timing (docs/spec-language.md, "Rule templates" and "Timers"): `after a within N s b` is
late at the first wait that carries a trigger past N s, and open at the end like `eventually`;
both verifiers agree; timers have no ceiling that rejects a long wait; the shipped specs'
timed rules say what their manual lines mean."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from checker_support import SHIPPED, compile_text, run, run_compiled
from macoplanner.checker.fuzz_check import Checks
from macoplanner.compiler.semantics.compiled import compile_device
from macoplanner.grammar.loader import load_spec

TOY = """device toy {
  manual m "toy.md"
  state a: bool = false
  state b: bool = false
  control A: button
  control B: button
  action press(A) {
    set a = true
    set b = false
  }
  action press(B) {
    set b = true
    set a = false
  }
  rule r: after a within BOUND b @m:1 "line one"
}
"""


def _wait(seconds: float) -> dict[str, Any]:
    return {"action": "wait", "seconds": seconds}


def _press(name: str) -> dict[str, Any]:
    return {"action": "press", "target": name}


def _found(tmp: Path, steps: list[dict[str, Any]], bound: str = "30 s",
           initial: dict[str, Any] | None = None) -> set[tuple[str, int]]:
    """Rule violations of the optimized verifier, checked against the reference."""
    cd = compile_text(tmp, TOY.replace("BOUND", bound))
    device = load_spec([str(tmp / "toy.maco")]).spec.device("toy")
    plan = {"device": "toy", "initial_state": initial or {}, "steps": steps}
    failure, _, _ = Checks(device, cd).differential(plan)
    assert failure is None, failure.message
    return {(f.rule, f.step) for f in run_compiled(cd, steps, initial).findings}


def test_a_response_in_time_is_accepted(tmp_path: Path) -> None:
    steps = [_press("A"), _wait(20), _wait(10), _press("B"), _wait(3600)]
    assert _found(tmp_path, steps) == set()


def test_late_at_the_wait_that_passes_the_bound(tmp_path: Path) -> None:
    steps = [_press("A"), _wait(20), _wait(20), _press("B")]
    assert _found(tmp_path, steps) == {("r", 3)}


def test_the_bound_counts_from_the_oldest_unanswered_trigger(tmp_path: Path) -> None:
    # a second trigger does not restart the clock; a response answers both
    steps = [_press("A"), _wait(20), _press("A"), _wait(20), _press("B")]
    assert _found(tmp_path, steps) == {("r", 4)}
    steps = [_press("A"), _wait(20), _press("B"), _press("A"), _wait(20), _press("B")]
    assert _found(tmp_path, steps) == set()


def test_a_plan_that_ends_unanswered_is_rejected_before_the_bound(tmp_path: Path) -> None:
    assert _found(tmp_path, [_press("A"), _wait(5)]) == {("r", 2)}


def test_zero_seconds_means_before_any_time_passes(tmp_path: Path) -> None:
    assert _found(tmp_path, [_press("A"), _press("B"), _wait(1)], "0 s") == set()
    assert _found(tmp_path, [_press("A"), _wait(1), _press("B")], "0 s") == {("r", 2)}


def test_a_bound_on_a_response_the_automaton_simplifies_away(tmp_path: Path) -> None:
    """G(a -> F a) needs no atom; the clock still reads a (found by the random devices)."""
    cd = compile_text(tmp_path, TOY.replace("after a within BOUND b", "after a within 0 s a"))
    assert run_compiled(cd, [_press("A"), _wait(5)]).findings == []


def test_the_bound_is_read_in_its_unit(tmp_path: Path) -> None:
    steps = [_press("A"), _wait(90), _press("B")]
    assert _found(tmp_path, steps, "2 min") == set()
    assert _found(tmp_path, steps, "1 min") == {("r", 2)}


def test_an_unknown_trigger_starts_the_clock(tmp_path: Path) -> None:
    cd = compile_text(tmp_path, TOY.replace("BOUND", "30 s"))
    res = run_compiled(cd, [_wait(60), _press("B")], state={"a": None})
    assert [(f.rule, f.step) for f in res.findings if f.kind == "ltl"] == [("r", 1)]
    assert "cannot be shown" in next(f.message for f in res.findings if f.kind == "ltl")


def test_a_bound_that_is_not_a_duration_is_a_spec_error(tmp_path: Path) -> None:
    from macoplanner.grammar.diagnostics import SpecError

    with pytest.raises(SpecError, match="not a duration"):
        compile_text(tmp_path, TOY.replace("BOUND", "30 mW"))


# ------------------------------------------------------------------ the shipped specs

SENSOR_LOSS = {"engine": "RUNNING", "sensors_ok": False, "rpm": 1500, "oil_bar": 4,
               "batt_v": 28, "temp_c": 80, "run_s": 600, "no_load_s": 600}


def test_engine_sensor_loss_running_for_hours_is_rejected() -> None:
    """Line 302, "without delay": it was `eventually`, which accepted 10 h of running."""
    steps = [_wait(36000), {"action": "move_to", "target": "PANEL_OFF"}, _press("PANEL_OFF")]
    res = run("engine", steps, SENSOR_LOSS, folder=SHIPPED)
    assert ("ltl", "stop_after_sensor_loss", 1) in {(f.kind, f.rule, f.step)
                                                    for f in res.findings}


def test_generator_ack_of_f01_needs_the_900_s_cooling_time() -> None:
    cold = {"fault": "F01", "coolant_c": 65, "stopped_s": 300, "since_f01_s": 300,
            "compartment_ok": True}
    ack = [{"action": "move_to", "target": "OFF_BUTTON"}, _press("OFF_BUTTON")]
    early = run("generator", ack, cold, folder=SHIPPED)
    assert [(f.rule, f.step) for f in early.findings] == [("cooling_time_before_f01_ack", 2)]
    assert run("generator", [_wait(600), *ack], cold, folder=SHIPPED).findings == []


@pytest.mark.parametrize(("name", "initial"), [
    ("laser", {"key": "ON"}),
    ("motor_drive", {}),
    ("engine", {}),
])
def test_a_wait_of_a_day_and_more_is_legal(name: str, initial: dict[str, Any]) -> None:
    """Timers have no range: a 24 h (or 30 day) wait is no value out of range."""
    for seconds in (86400, 86401, 30 * 86400):
        res = run(name, [_wait(seconds)], initial, folder=SHIPPED)
        assert res.findings == [], (name, seconds, [f.message for f in res.findings])


def test_every_shipped_timer_has_no_ceiling() -> None:
    """Every state a wait advances in seconds (the engine's hour meter is a 6-digit display)."""
    spec = load_spec([str(SHIPPED)]).spec
    for device in spec.devices:
        timers = {e.var for a in device.actions if a.pattern.primitive == "wait"
                  for e in a.effects if e.op in ("+=", "-=")}
        for s in device.states:
            if s.name in timers and s.unit == "s":
                assert s.range is None, (device.name, s.name)
        compile_device(device)
