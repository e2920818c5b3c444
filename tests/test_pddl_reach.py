"""Reachability through Fast Downward: plans found and verified, unreachable goals explained.

The diagnostics panel (`tests/specs/pddl/diag.maco`) has one task per reason a goal can be
unreachable; the shipped specs give the procedure tasks and the generated diagnostic subset.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import pytest

from macoplanner.cli import main
from macoplanner.compiler.pddl.tasksets import SHIPPED_DEVICES
from pddl_support import PANEL, SPECS, handle


def solve(name: str, init: dict, goal, folder: Path = SPECS):
    from macoplanner.compiler.pddl.task import resolve
    from macoplanner.planner_bridge.fast_downward import solve_task

    h = handle(name, folder)
    task = resolve(h.linked, init, goal)
    return h, task, solve_task(h, task)


def accepted(name: str, plan: dict, folder: Path = SPECS) -> bool:
    from macoplanner.checker.verify import Verifier

    report = Verifier(handle(name, folder).linked.cd).check_plan(plan)
    return report.verdict == "accepted"


def reach_json(tmp_path: Path, task: dict, capsys, folder: Path = SPECS) -> tuple[int, dict]:
    f = tmp_path / "task.json"
    f.write_text(json.dumps(task), encoding="utf-8")
    rc = main(["reach", str(f), "--specs", str(folder), "--format", "json"])
    out = capsys.readouterr().out
    return rc, json.loads(out) if out.strip() else {}


# ------------------------------------------------------------------ the diagnostics panel

UNREACHABLE = [
    # (goal, bare model reachable, minimal blocking sets)
    ({"stage": "C"}, True, [["stage_steps"]]),  # behind a mode change the FSM lacks
    ("lamp & !armed", True, [["lamp_only_when_armed"]]),  # forbidden by an invariant
    ("armed & !lamp", True, [["fire_after_arming"]]),  # an eventuality left open
    ("level > 95 %", True, [["level_range"]]),  # outside a parameter's range
    ({"sealed": True}, False, []),  # nothing on the panel sets it
]


@pytest.mark.parametrize(("goal", "bare", "blocking"), UNREACHABLE,
                         ids=["fsm", "invariant", "eventuality", "parameter", "bare"])
def test_unreachable_goals_are_explained(goal, bare, blocking, tmp_path, capsys):
    rc, doc = reach_json(tmp_path, {"device": "panel", "goal": goal}, capsys, PANEL)
    assert rc == 1
    assert doc == {"reachable": False, "plan": None, "blocking": blocking,
                   "bare_model_reachable": bare}


def test_reachable_goal_gets_the_shortest_verified_plan(tmp_path, capsys):
    task = {"device": "panel", "initial_state": {}, "goal": {"stage": "B", "lamp": True}}
    rc, doc = reach_json(tmp_path, task, capsys, PANEL)
    assert rc == 0 and doc["reachable"] and doc["blocking"] == []
    steps = doc["plan"]["steps"]
    assert len(steps) == 5
    assert {"action": "wait", "seconds": 10} in steps  # the warm-up, to the threshold
    assert accepted("panel", doc["plan"], PANEL)


def test_human_output_names_the_blocking_rule_and_the_violation(tmp_path, capsys):
    f = tmp_path / "t.json"
    f.write_text(json.dumps({"device": "panel", "goal": {"stage": "C"}}), encoding="utf-8")
    assert main(["reach", str(f), "--specs", str(PANEL)]) == 1
    out = capsys.readouterr().out
    assert "stage_steps" in out and "STAGE_A → STAGE_C" in out and "not in the table" in out


def test_fast_downward_is_as_short_as_the_exploration():
    from macoplanner.compiler.pddl.explore import shortest_path

    for goal in ({"stage": "B", "lamp": True}, {"ready": True, "level": 90}):
        _, _, sol = solve("panel", {}, goal, PANEL)
        path, _ = shortest_path(sol.exploration)
        assert len(sol.actions) == len(path)


def test_reach_writes_the_pddl_it_solved(tmp_path, capsys):
    f = tmp_path / "t.json"
    f.write_text(json.dumps({"device": "panel", "goal": {"ready": True}}), encoding="utf-8")
    assert main(["reach", str(f), "--specs", str(PANEL), "--pddl-out",
                 str(tmp_path / "out")]) == 0
    capsys.readouterr()
    domain = (tmp_path / "out" / "domain.pddl").read_text(encoding="utf-8")
    assert "(:action wait_until_warm_s_reaches_10s" in domain


def test_a_disagreement_is_a_bug_not_an_answer(tmp_path, capsys, monkeypatch):
    """If the checker rejected the planner's plan for a constraint the PDDL encodes, reach
    must fail loudly (exit 3, both views), never print a plan."""
    from macoplanner.planner_bridge import refine

    real = refine.verify_actions

    def hostile(linked, actions, x0):
        result = real(linked, actions, x0)
        if actions:
            from macoplanner.compiler.semantics.findings import Finding

            result.findings.append(Finding("fsm", "stage_steps", 1, "injected by the test",
                                           list(x0), None, None))
        return result

    monkeypatch.setattr(refine, "verify_actions", hostile)
    f = tmp_path / "t.json"
    f.write_text(json.dumps({"device": "panel", "goal": {"stage": "B"}}), encoding="utf-8")
    assert main(["reach", str(f), "--specs", str(PANEL), "--format", "json"]) == 3
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "disagree" in captured.err and "injected by the test" in captured.err


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize(("task", "needle"), [
    ({"device": "panle", "goal": {"stage": "B"}}, "did you mean 'panel'"),
    ({"device": "panel", "goal": {"stgae": "B"}}, "did you mean 'stage'"),
    ({"device": "panel", "goal": {"stage": "D"}}, "not a value of stage"),
    ({"device": "panel", "goal": "stage == "}, "does not parse"),
    ({"device": "panel", "goal": "press(ARM)"}, "is an action"),
    ({"device": "panel", "initial_state": {"armed": "yes"}, "goal": {"armed": True}},
     "boolean"),
    ({"device": "panel", "goal": {"armed": True}, "extra": 1}, "unknown key 'extra'"),
    ({"device": "panel", "goal": {}}, "the goal is empty"),
    ({"device": "panel", "initial_state": {"armed": None}, "goal": {"lamp": True}},
     "got null"),
])
def test_bad_tasks_exit_2_with_a_precise_message(task, needle, tmp_path, capsys):
    f = tmp_path / "task.json"
    f.write_text(json.dumps(task), encoding="utf-8")
    assert main(["reach", str(f), "--specs", str(PANEL)]) == 2
    err = capsys.readouterr().err
    assert needle in err and "task.json:" in err


def test_a_task_too_large_for_the_cap_exits_2(tmp_path, capsys):
    f = tmp_path / "task.json"
    f.write_text(json.dumps({"device": "panel", "goal": {"stage": "B", "lamp": True}}),
                 encoding="utf-8")
    assert main(["reach", str(f), "--specs", str(PANEL), "--max-states", "3"]) == 2
    assert "cannot decide this task within 3 abstract states" in capsys.readouterr().err


def test_unreadable_task_and_specs_exit_2(tmp_path, capsys):
    assert main(["reach", str(tmp_path / "missing.json"), "--specs", str(PANEL)]) == 2
    assert "no such file" in capsys.readouterr().err
    f = tmp_path / "t.json"
    f.write_text("{not json", encoding="utf-8")
    assert main(["reach", str(f), "--specs", str(PANEL)]) == 2
    assert "invalid JSON" in capsys.readouterr().err
    f.write_text(json.dumps({"device": "panel", "goal": {"armed": True}}), encoding="utf-8")
    assert main(["reach", str(f), "--specs", str(tmp_path / "nowhere")]) == 2
    assert "no such file or folder" in capsys.readouterr().err


# ------------------------------------------------------------------ shipped specs


def _procedure_cases():
    from macoplanner.grammar.loader import load_spec

    cases = []
    res = load_spec([str(SPECS)])
    if not res.ok:
        return cases
    for name in SHIPPED_DEVICES:
        dev = res.spec.device(name)
        if dev is None:
            continue
        for proc in dev.procedures:
            cases.append(pytest.param(name, proc.name, id=f"{name}-{proc.name}"))
    return cases


@functools.cache
def _procedure_tasks(name: str):
    from macoplanner.compiler.pddl.tasksets import procedure_tasks
    from macoplanner.grammar.loader import load_spec

    res = load_spec([str(SPECS)])
    return {t.name: t for t in procedure_tasks(res.spec.device(name), handle(name).linked)}


@pytest.mark.slow
@pytest.mark.parametrize(("device", "procedure"), _procedure_cases())
def test_every_procedure_postcondition_is_reached_from_its_precondition(device, procedure):
    task = _procedure_tasks(device).get(procedure)
    if task is None:
        pytest.skip(f"{procedure} has no postcondition or no state where its pre holds")
    _, _, sol = solve(device, task.initial_state, task.goal)
    assert sol.reachable, f"{procedure}: {task.goal} not reached from {task.initial_state}"
    assert accepted(device, sol.plan)


@functools.cache
def _subset():
    from macoplanner.compiler.pddl.tasksets import shipped_subset

    return shipped_subset(str(SPECS), 50)


@pytest.mark.slow
def test_generated_diagnostic_subset_is_deterministic_and_all_reachable():
    from macoplanner.compiler.pddl.tasksets import shipped_subset

    tasks = _subset()
    assert len(tasks) == 50
    assert [t.document() for t in shipped_subset(str(SPECS), 50)] == \
        [t.document() for t in tasks]
    failures = []
    for t in tasks:
        _, _, sol = solve(t.device, t.initial_state, t.goal)
        if not sol.reachable or not accepted(t.device, sol.plan):
            failures.append(t.name)
    assert failures == []


@pytest.mark.slow
@pytest.mark.parametrize(("device", "init", "goal", "bare", "blocking"), [
    ("laser", {}, {"emission": "ON", "key": "OFF"}, False, []),
    ("engine", {}, {"estop": True}, True, [["estop_only_in_danger"]]),
], ids=["laser-outside-bare-model", "engine-rule"])
def test_shipped_unreachable_tasks(device, init, goal, bare, blocking, tmp_path, capsys):
    assert (SPECS / f"{device}.maco").exists(), f"the shipped spec {device} is missing"
    rc, doc = reach_json(tmp_path, {"device": device, "initial_state": init, "goal": goal},
                         capsys)
    assert rc == 1
    assert doc["bare_model_reachable"] is bare
    assert doc["blocking"] == blocking


@pytest.mark.slow
def test_reach_output_is_deterministic(tmp_path, capsys):
    task = {"device": "generator", "initial_state": {"engine": "RUNNING", "load": "ON",
                                                     "voltage_ok": True, "ac_ok_s": 100,
                                                     "high_ambient_temp": False,
                                                     "high_prior_load": False},
            "goal": "engine == STOPPED & !estop & !estop_trip"}
    first = reach_json(tmp_path, task, capsys)
    assert first[0] == 0
    assert [s["action"] for s in first[1]["plan"]["steps"]] == ["toggle", "press"]
    assert reach_json(tmp_path, task, capsys) == first
