"""`macoplanner export pddl`: the files, their determinism, and the parse round trip."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from macoplanner.cli import main
from pddl_support import PANEL, SPECS


def export(tmp_path: Path, capsys, *extra: str, folder: Path = PANEL, device: str = "panel",
           task: dict | None = None, out: str = "out") -> tuple[int, dict]:
    argv = ["export", "pddl", "--specs", str(folder), "--device", device,
            "-o", str(tmp_path / out), "--format", "json", *extra]
    if task is not None:
        f = tmp_path / f"{out}-task.json"
        f.write_text(json.dumps(task), encoding="utf-8")
        argv += ["--task", str(f)]
    rc = main(argv)
    text = capsys.readouterr().out
    return rc, json.loads(text) if rc == 0 else {}


TASK = {"device": "panel", "initial_state": {}, "goal": {"stage": "B", "lamp": True}}


def test_export_writes_domain_problem_and_action_table(tmp_path, capsys):
    rc, summary = export(tmp_path, capsys, task=TASK)
    assert rc == 0
    out = tmp_path / "out"
    domain = (out / "domain.pddl").read_text(encoding="utf-8")
    problem = (out / "problem.pddl").read_text(encoding="utf-8")
    table = json.loads((out / "actions.json").read_text(encoding="utf-8"))
    assert summary["device"] == "panel" and summary["rules"] == "all"
    assert set(summary["enforced"]) == {"stage_steps", "level_range", "lamp_only_when_armed",
                                        "fire_after_arming", "level"}
    for name in ("press_arm", "press_fire", "toggle_power_on", "rotate_stage_b",
                 "wait_until_warm_s_reaches_10s", "finish"):
        assert f"(:action {name}" in domain
        assert name in table
    assert table["rotate_stage_b"] == {"action": "rotate", "target": "STAGE", "value": "B"}
    # the comments name the rule and the manual passage behind a precondition
    assert "; fsm stage_steps" in domain and "diag.md:14" in domain
    assert "; rule lamp_only_when_armed = G(lamp -> armed)" in domain
    assert "(:goal" in problem and "(finished)" in problem


def test_export_is_byte_identical_run_to_run(tmp_path, capsys):
    export(tmp_path, capsys, task=TASK, out="a")
    export(tmp_path, capsys, task=TASK, out="b")
    for name in ("domain.pddl", "problem.pddl", "actions.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_rule_levels_encode_what_they_say(tmp_path, capsys):
    enforced = {}
    for level in ("none", "safety", "all"):
        rc, summary = export(tmp_path, capsys, "--rules", level, out=level)
        assert rc == 0
        enforced[level] = set(summary["enforced"])
    assert enforced["none"] == set()
    assert enforced["safety"] == {"stage_steps", "level_range", "level"}
    assert enforced["all"] == enforced["safety"] | {"lamp_only_when_armed",
                                                    "fire_after_arming"}
    bare = (tmp_path / "none" / "domain.pddl").read_text(encoding="utf-8")
    assert "rule_" not in bare and "fsm stage_steps" not in bare


def test_written_files_parse_with_pddl_and_unified_planning(tmp_path, capsys):
    from macoplanner.compiler.pddl import model, up
    from macoplanner.compiler.pddl.explore import explore_task, level_ids
    from macoplanner.compiler.pddl.loading import load_device
    from macoplanner.compiler.pddl.task import resolve

    rc, summary = export(tmp_path, capsys, task=TASK)
    assert rc == 0
    d, p = summary["domain"], summary["problem"]
    domain, problem = up.read_pddl_lib(d, p)
    assert {a.name for a in domain.actions} >= {"press_arm", "finish"}
    assert problem.name == "panel_task"
    parsed = up.read(d, p)
    # the task built directly with unified-planning is the one the files describe
    h = load_device(str(PANEL), "panel")
    rt = resolve(h.linked, TASK["initial_state"], TASK["goal"])
    ex = explore_task(h.linked, rt.x0, rt.goal, level_ids(h.linked.cd, "all"),
                      stop_at_goal=True, truncate=True)
    built = up.to_problem(model.build(ex))
    assert up.compare(built, parsed) == []


def test_fast_downward_solves_the_exported_files(tmp_path, capsys):
    from macoplanner.planner_bridge.fast_downward import run_planner

    rc, summary = export(tmp_path, capsys, task=TASK)
    assert rc == 0
    run = run_planner(Path(summary["domain"]).read_text(encoding="utf-8"),
                      Path(summary["problem"]).read_text(encoding="utf-8"))
    assert run.status == "solved" and run.actions[-1] == "finish"
    table = json.loads(Path(summary["actions_file"]).read_text(encoding="utf-8"))
    assert all(name in table for name in run.actions)


@pytest.mark.slow
def test_any_plan_of_the_unified_planning_task_is_legal():
    """A satisficing planner (lama-first through unified-planning) on the task built with
    unified-planning's API: its plan is a legal explored path and the checker accepts it."""
    from macoplanner.checker.verify import Verifier
    from macoplanner.compiler.pddl import up
    from macoplanner.compiler.pddl.loading import load_device
    from macoplanner.compiler.pddl.task import resolve
    from macoplanner.planner_bridge.fast_downward import follow, plan_json, solve_task

    h = load_device(str(PANEL), "panel")
    rt = resolve(h.linked, {}, TASK["goal"])
    sol = solve_task(h, rt)
    names = up.solve(up.to_problem(sol.task_pddl))
    assert names is not None and names[-1] == "finish"
    plan = plan_json(h, {}, follow(sol.exploration, names))
    assert Verifier(h.linked.cd).check_plan(plan).verdict == "accepted"


@pytest.mark.slow
@pytest.mark.parametrize("device", ["generator", "engine", "motor_drive", "laser"])
def test_shipped_devices_export_and_parse(device, tmp_path, capsys):
    from macoplanner.compiler.pddl import up

    assert (SPECS / f"{device}.maco").exists(), f"the shipped spec {device} is missing"
    rc, summary = export(tmp_path, capsys, "--max-states", "60", folder=SPECS,
                         device=device)
    assert rc == 0 and summary["states"] <= 60
    up.read_pddl_lib(summary["domain"], summary["problem"])
    assert up.read(summary["domain"], summary["problem"]).actions


@pytest.mark.parametrize(("args", "task", "needle"), [
    (["--device", "panle"], None, "did you mean 'panel'"),
    (["--device", "panel"], {"device": "generator", "goal": {"armed": True}},
     "the task is for device 'generator'"),
    (["--device", "panel"], {"device": "panel", "goal": {"armd": True}},
     "did you mean 'armed'"),
    (["--device", "panel", "--max-states", "0"], None, "--max-states"),
])
def test_bad_export_input_exits_2(args, task, needle, tmp_path, capsys):
    argv = ["export", "pddl", "--specs", str(PANEL), "-o", str(tmp_path / "o"), *args]
    if task is not None:
        f = tmp_path / "t.json"
        f.write_text(json.dumps(task), encoding="utf-8")
        argv += ["--task", str(f)]
    assert main(argv) == 2
    assert needle in capsys.readouterr().err


def test_usage_errors_exit_2(tmp_path, capsys):
    base = ["export", "pddl", "--specs", str(PANEL), "--device", "panel"]
    assert main([*base, "-o", str(tmp_path), "--rules", "most"]) == 2
    assert main(base) == 2  # no -o
    (tmp_path / "file").write_text("x", encoding="utf-8")
    assert main([*base, "-o", str(tmp_path / "file")]) == 2
    assert "not a folder" in capsys.readouterr().err
