"""`only when C` on an action: permitted only under C, in the checker, the reference, fmt and
the planners (issue class 5: the emergency stop as a shortcut)."""

from __future__ import annotations

from pathlib import Path

import pytest

from checker_support import SHIPPED, compile_text, rules_at, run, run_compiled, step
from macoplanner.checker.reference import ReferenceVerifier
from macoplanner.compiler.fmt.printer import format_parsed
from macoplanner.grammar.loader import load_spec
from macoplanner.grammar.parser import parse_condition, parse_source
from pddl_support import handle

TOY = """device toy {
  manual m "toy.md"
  state emergency: bool = false @m:1
  state running: bool = true @m:1
  control STOP: button @m:1
  control ESTOP: estop @m:1
  action press(STOP) {
    set running = false
  } @m:2
  action press(ESTOP) {
    only when emergency @m:3 "line three"
    set running = false
  } @m:2
}
"""
ESTOP = [step("press", "ESTOP")]


@pytest.fixture
def toy(tmp_path: Path):
    return compile_text(tmp_path, TOY)


def test_the_action_outside_its_condition_is_a_safety_violation(toy) -> None:
    assert rules_at(run_compiled(toy, ESTOP)) == {("safety", "press_ESTOP_only_when", 1)}
    assert run_compiled(toy, ESTOP, {"emergency": True}).accepted


def test_the_reference_reads_it_the_same_way(tmp_path: Path, toy) -> None:
    device = load_spec([str(tmp_path / "toy.maco")]).spec.device("toy")
    assert device is not None
    ref = ReferenceVerifier(device, parse_condition)
    plan = {"device": "toy", "steps": ESTOP}
    assert ref.run(plan).triples() == {("safety", "press_ESTOP_only_when", 1)}
    assert ref.run({**plan, "initial_state": {"emergency": True}}).accepted


def test_fmt_prints_it_inside_the_action_only() -> None:
    out = format_parsed(parse_source(TOY, "toy.maco"))
    assert '    only when emergency @m:3 "line three"\n' in out
    assert "safety" not in out


def test_it_keeps_its_provenance(tmp_path: Path, toy) -> None:
    device = load_spec([str(tmp_path / "toy.maco")]).spec.device("toy")
    assert device is not None
    (clause,) = device.safety
    assert clause.from_action and clause.provenance is not None
    assert clause.provenance.lines == (3, 3)


def test_generator_estop_is_for_an_emergency() -> None:
    loaded = {"engine": "RUNNING", "load": "ON", "voltage_ok": True}
    plan = [step("press", "ESTOP")]
    assert ("safety", "press_ESTOP_only_when", 1) in rules_at(
        run("generator", plan, loaded, folder=SHIPPED))
    # TG-07 step 6: the load goes OFF after the stop (glossary, line 510)
    tg07 = [*plan, step("toggle", "LOAD_SWITCH", "OFF")]
    assert run("generator", tg07, {**loaded, "emergency": True}, folder=SHIPPED).accepted


@pytest.mark.slow
@pytest.mark.parametrize(("extra", "steps"), [
    ({"high_ambient_temp": False, "high_prior_load": False},
     ["toggle(LOAD_SWITCH, OFF)", "press(OFF_BUTTON)"]),
    ({"high_ambient_temp": False, "high_prior_load": True}, ["toggle(LOAD_SWITCH, OFF)", "wait", "press(OFF_BUTTON)"]),
], ids=["no-cooldown", "cooldown"])
def test_reach_stops_a_loaded_generator_the_normal_way(extra, steps) -> None:
    from macoplanner.compiler.pddl.task import resolve
    from macoplanner.planner_bridge.fast_downward import solve_task

    h = handle("generator", SHIPPED)
    init = {"engine": "RUNNING", "load": "ON", "voltage_ok": True, "run_s": 600,
            "ac_ok_s": 600, **extra}
    task = resolve(h.linked, init, {"engine": "STOPPED"})
    sol = solve_task(h, task)
    assert sol.reachable and "press_ESTOP_only_when" in sol.enforced
    texts = [t.split("  (")[0] for t in sol.steps_text]
    assert [t if not t.startswith("wait") else "wait" for t in texts] == steps
    # the unconfirmed facts were searched at the value that permits least
    assert task.assumed == {"compartment_ok": False, "estop_cause_corrected": False}


def test_the_emergency_stays_reachable_in_an_emergency() -> None:
    from macoplanner.compiler.pddl.task import resolve
    from macoplanner.planner_bridge.fast_downward import solve_task

    h = handle("generator", SHIPPED)
    init = {"engine": "RUNNING", "load": "ON", "voltage_ok": True, "emergency": True}
    sol = solve_task(h, resolve(h.linked, init, {"estop": True}))
    assert sol.reachable and [t.split("  (")[0] for t in sol.steps_text] == \
        ["press(ESTOP)", "toggle(LOAD_SWITCH, OFF)"]
