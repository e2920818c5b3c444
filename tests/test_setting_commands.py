"""Setting a control to a named position is one command, whichever primitive writes it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from macoplanner.cli import main

SPECS = Path(__file__).resolve().parent.parent / "specs"


def _check(tmp_path: Path, capsys: pytest.CaptureFixture[str], steps: list[dict]) -> dict:
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"device": "generator", "initial_state": {}, "steps": steps}))
    main(["check", str(plan), "--specs", str(SPECS), "--format", "json", "--no-cache"])
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("primitive", ["toggle", "rotate"])
def test_load_on_while_stopped_is_rejected_by_either_primitive(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], primitive: str) -> None:
    report = _check(tmp_path, capsys,
                    [{"action": primitive, "target": "LOAD_SWITCH", "value": "ON"}])
    assert report["verdict"] == "rejected"
    rules = {(v["rule"], v["step"]) for v in report["violations"]}
    assert ("switch_on_only_if_voltage_ok", 1) in rules


def test_a_numeric_rotation_is_the_position_it_points_at(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`rotate(LOAD_SWITCH, 15 deg)` throws the lever up to ON; 10 deg leaves it between the
    detents, which counts as no position (a violation, never "the setting stays")."""
    report = _check(tmp_path, capsys, [{"action": "rotate", "target": "LOAD_SWITCH",
                                        "value": 15, "unit": "deg"}])
    assert ("switch_on_only_if_voltage_ok", 1) in {(v["rule"], v["step"])
                                                   for v in report["violations"]}
    report = _check(tmp_path, capsys, [{"action": "rotate", "target": "LOAD_SWITCH",
                                        "value": 10, "unit": "deg"}])
    assert [(v["kind"], v["rule"]) for v in report["violations"]] == [
        ("parameter", "detent:LOAD_SWITCH")]
