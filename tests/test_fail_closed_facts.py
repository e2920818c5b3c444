"""Facts declared `= unknown`: no permissive default, the rejection names the fact to
confirm, counters agree with the latches of the start state, lint W034 (issue classes 2, 3)."""

from __future__ import annotations

from pathlib import Path

import pytest

from checker_support import SHIPPED, compile_text, rules_at, run, run_compiled, step
from macoplanner.checker.reference import ReferenceVerifier, Unknown
from macoplanner.compiler.fmt.printer import format_parsed
from macoplanner.compiler.semantics.facts import permissive, restrictive
from macoplanner.grammar.loader import load_spec
from macoplanner.grammar.parser import parse_condition, parse_source

TOY = """device toy {
  manual m "toy.md"
  state inside_empty: bool = unknown @m:1 "line one"
  state announced: bool = false @m:2
  control SHUTTER: switch {CLOSED, OPEN} @m:1
  control GO: button @m:1
  safety opening_needs_check: when !inside_empty | !announced forbid toggle(SHUTTER, OPEN) @m:2
}
"""
OPEN = [step("toggle", "SHUTTER", "OPEN")]


@pytest.fixture
def toy(tmp_path: Path):
    return compile_text(tmp_path, TOY)


def test_an_unknown_fact_rejects_and_names_what_to_confirm(toy) -> None:
    res = run_compiled(toy, OPEN, {"announced": True})
    assert not res.accepted
    (f,) = res.findings
    assert (f.kind, f.rule, f.unknown) == ("safety", "opening_needs_check", ("inside_empty",))
    assert "confirm inside_empty in the state" in f.message


def test_the_announcement_alone_does_not_open_on_a_person_inside(toy) -> None:
    assert not run_compiled(toy, OPEN, {"announced": True, "inside_empty": False}).accepted
    assert run_compiled(toy, OPEN, {"announced": True, "inside_empty": True}).accepted


def test_an_unknown_fact_nothing_reads_does_not_reject(toy) -> None:
    assert run_compiled(toy, [step("press", "GO")]).accepted


def test_the_reference_does_not_guess_an_unknown_fact(tmp_path: Path, toy) -> None:
    device = load_spec([str(tmp_path / "toy.maco")]).spec.device("toy")
    assert device is not None
    ref = ReferenceVerifier(device, parse_condition)
    with pytest.raises(Unknown, match="inside_empty"):
        ref.run({"device": "toy", "initial_state": {"announced": True}, "steps": OPEN})
    given = {"announced": True, "inside_empty": False}
    res = ref.run({"device": "toy", "initial_state": given, "steps": OPEN})
    assert ("safety", "opening_needs_check", 1) in res.triples()


def test_unknown_default_is_printed_back() -> None:
    pf = parse_source(TOY, "toy.maco")
    assert "state inside_empty: bool = unknown" in format_parsed(pf)


def test_permissive_and_restrictive_values_follow_polarity(tmp_path: Path, toy) -> None:
    device = load_spec([str(tmp_path / "toy.maco")]).spec.device("toy")
    assert device is not None
    assert permissive(device) == {"inside_empty": {True}, "announced": {True}}
    assert restrictive(device) == {"inside_empty": False, "announced": False}
    assert toy.restrictive == {"inside_empty": False}


def test_lint_warns_on_a_permissive_default(tmp_path: Path) -> None:
    from macoplanner.compiler.lint.checks import static_checks

    text = TOY.replace("inside_empty: bool = unknown", "inside_empty: bool = true")
    (tmp_path / "toy.md").write_text("line one\nline two\n", encoding="utf-8")
    (tmp_path / "toy.maco").write_text(text, encoding="utf-8")
    diags = static_checks(load_spec([str(tmp_path / "toy.maco")])).diagnostics
    w = [d for d in diags if d.code == "W034"]
    assert [(d.line, "inside_empty" in d.message) for d in w] == [(3, True)]
    # `announced` defaults to false, the restrictive value: no warning for it
    assert not any("announced" in d.message for d in w)


# ------------------------------------------------------------------ the shipped specs


def test_laser_shutter_with_a_person_inside_is_rejected() -> None:
    given = {"key": "ON", "warmed_up": True, "warmup_s": 120, "emission": "ON",
             "emission_s": 8, "emission_stable": True, "aiming_area_clear": True,
             "beam_path_clear": True, "target_in_place": True, "eyewear_worn": True,
             "output_in_tolerance": True}
    opened = [step("toggle", "SHUTTER", "OPEN")]
    clause = ("safety", "sr02_aiming_area_checked_before_shutter_open", 1)
    inside = run("laser", opened, {**given, "enclosure_empty": False}, folder=SHIPPED)
    assert clause in rules_at(inside)
    unconfirmed = run("laser", opened, given, folder=SHIPPED)
    assert clause in rules_at(unconfirmed)
    assert run("laser", opened, {**given, "enclosure_empty": True}, folder=SHIPPED).accepted


def test_engine_latched_low_oil_trip_cannot_be_reset_and_restarted() -> None:
    trip = {"engine": "STOPPED", "murphy_trip": True, "murphy_contact": "OPEN",
            "trip_cause": "LOW_OIL", "stopped_s": 60, "temp_c": 80, "area_clear": True,
            "daily_checks_done": True, "fuel_ok": True}
    plan = [step("press", "RESET_MURPHY"), step("press", "START_BTN")]
    res = run("engine", plan, trip, folder=SHIPPED)
    assert ("safety", "no_restart_before_technician", 2) in rules_at(res)
    signed = run("engine", plan, {**trip, "technician_cleared": True}, folder=SHIPPED)
    assert signed.accepted


def test_a_tripped_breaker_in_the_start_state_is_a_trip() -> None:
    wait = [step("wait", seconds=1)]
    res = run("engine", wait, {"breaker_tripped": True}, folder=SHIPPED)
    assert ("ltl", "breaker_trip_counted", 1) in rules_at(res)
    counted = {"breaker_tripped": True, "breaker_trips": 1}
    assert not any(f.rule == "breaker_trip_counted"
                   for f in run("engine", wait, counted, folder=SHIPPED).findings)


GUARDED = """device toy {
  manual m "toy.md"
  state f: bool = unknown @m:1 "line one"
  state done: bool = false @m:2
  control B: button @m:1
  control C: button @m:1
  action press(B) {
    set done = true when f @m:2
  } @m:2
  safety c_only_without_f: when f forbid press(C) @m:2
}
"""


def test_reach_never_relies_on_the_value_an_unconfirmed_fact_was_searched_at(
        tmp_path: Path) -> None:
    """f is searched at true (the value no constraint reads as permitting), where press(B)
    reaches the goal; with f unknown it may not, so the plan is refused, never verified."""
    from macoplanner.compiler.pddl.task import resolve
    from macoplanner.planner_bridge.fast_downward import solve_task
    from macoplanner.planner_bridge.refine import Disagreement
    from pddl_support import handle

    compile_text(tmp_path, GUARDED)
    h = handle("toy", tmp_path)
    task = resolve(h.linked, {}, {"done": True})
    assert task.assumed == {"f": True}
    with pytest.raises(Disagreement, match="relies on f"):
        solve_task(h, task)
    confirmed = resolve(h.linked, {"f": True}, {"done": True})
    assert solve_task(h, confirmed).reachable
