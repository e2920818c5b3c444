"""JSON Schemas: committed = generated, and schema and pydantic agree on what is valid.

Round trips: random documents (tests/strategies.py) → JSON → valid under the committed
schema → parsed back equal. Invalid documents (unknown keys, wrong types, missing fields) are
rejected by both. The examples of DESIGN.md §5 validate.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from jsonschema import Draft202012Validator
from pydantic import BaseModel, ValidationError

from macoplanner.grammar.loader import load_spec
from macoplanner.ir_schema import generate
from macoplanner.ir_schema import plan as P
from strategies import (
    check_reports,
    device_memories,
    device_states,
    devices,
    examples,
    plans,
    tasks,
)

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "tests" / "specs" / "example.maco"


def _validator(stem: str) -> Draft202012Validator:
    schema = json.loads((generate.SCHEMA_DIR / f"{stem}.json").read_text(encoding="utf-8"))
    Draft202012Validator.check_schema(schema)
    return Draft202012Validator(schema)


VALIDATORS = {stem: _validator(stem) for stem in generate.MODELS}


def _round_trip(stem: str, doc: BaseModel) -> None:
    text = doc.model_dump_json()
    errors = [e.message for e in VALIDATORS[stem].iter_errors(json.loads(text))]
    assert not errors, errors
    assert type(doc).model_validate_json(text) == doc


# ------------------------------------------------------------------ committed = generated


def test_committed_schemas_are_up_to_date() -> None:
    assert generate.stale() == [], "run `python -m macoplanner.ir_schema.generate`"


def test_check_flag_reports_stale_and_missing_schemas(tmp_path: Path, capsys) -> None:
    assert generate.main(["--out", str(tmp_path), "--check"]) == 1  # all missing
    assert generate.main(["--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"{s}.json" for s in generate.MODELS)
    assert generate.main(["--out", str(tmp_path), "--check"]) == 0
    (tmp_path / "plan.json").write_text("{}\n")
    capsys.readouterr()
    assert generate.main(["--out", str(tmp_path), "--check"]) == 1
    assert "plan.json" in capsys.readouterr().out


def test_output_is_deterministic() -> None:
    for model in generate.MODELS.values():
        text = generate.render(model)
        assert text == generate.render(model) and text.endswith("}\n")
        assert json.dumps(json.loads(text), indent=2, sort_keys=True, ensure_ascii=False) \
            + "\n" == text


# ------------------------------------------------------------------ round trips


@settings(max_examples=examples(1_500),  # five documents per example: ~15 ms
          suppress_health_check=[HealthCheck.too_slow])
@given(plans(), tasks(), device_states, device_memories, check_reports())
def test_documents_round_trip_through_json_and_their_schema(
        plan: P.Plan, task: P.Task, state: P.DeviceState, memory: P.DeviceMemory,
        report: P.CheckReport) -> None:
    # One example exercises every kind of document: the per-example overhead is paid once.
    for stem, doc in (("plan", plan), ("task", task), ("device_state", state),
                      ("device_memory", memory), ("check_report", report)):
        _round_trip(stem, doc)


@settings(max_examples=examples(300),  # validating a whole device IR: ~40 ms
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.data())
def test_devices_and_their_plans_round_trip(data: st.DataObject) -> None:
    device = data.draw(devices())
    _round_trip("device", device)
    _round_trip("plan", data.draw(plans(device)))


def test_the_example_spec_validates() -> None:
    spec = load_spec([EXAMPLE]).spec
    _round_trip("spec", spec)
    _round_trip("device", spec.devices[0])


# ------------------------------------------------------------------ invalid documents

INVALID: list[tuple[str, dict[str, Any]]] = [
    # unknown keys
    ("plan", {"device": "g", "steps": [], "speed": 3}),
    ("plan", {"device": "g", "steps": [{"action": "press", "target": "B", "force": 2}]}),
    ("task", {"device": "g", "goal": {}, "deadline": 5}),
    ("device_state", {"state": {}, "mode": "X"}),
    ("device_memory", {"device": "g", "mood": "ok"}),
    ("check_report", {"verdict": "accepted", "device": "g", "score": 1}),
    ("check_report", {"verdict": "rejected", "device": "g", "violations": [
        {"kind": "ltl", "rule": "r", "step": 1, "message": "m", "severity": "high"}]}),
    # wrong types and values
    ("plan", {"device": "g", "steps": "press(B)"}),
    ("plan", {"device": 7, "steps": []}),
    ("plan", {"device": "g", "steps": [{"action": "jump", "target": "B"}]}),
    ("plan", {"device": "g", "steps": [{"action": "press", "target": 5}]}),
    ("plan", {"device": "g", "initial_state": {"load": [1]}, "steps": []}),
    ("plan", {"device": "g", "initial_state": {"load": None}, "steps": []}),
    ("task", {"device": "g", "goal": ["engine"]}),
    ("device_state", {"state": []}),
    ("device_memory", {"control_states": {"A": {"x": 1}}}),
    ("check_report", {"verdict": "maybe", "device": "g"}),
    ("check_report", {"verdict": "rejected", "device": "g", "violations": [
        {"kind": "oops", "rule": "r", "step": 1, "message": "m"}]}),
    ("check_report", {"verdict": "rejected", "device": "g", "violations": [
        {"kind": "ltl", "rule": "r", "step": 1.5, "message": "m"}]}),
    ("check_report", {"verdict": "rejected", "device": "g", "violations": [
        {"kind": "ltl", "rule": "r", "step": 1, "message": "m",
         "source": {"file": "f", "lines": [1, 2, 3]}}]}),
    # missing fields
    ("plan", {"steps": []}),
    ("plan", {"device": "g"}),
    ("plan", {"device": "g", "steps": [{"target": "B"}]}),
    ("task", {"device": "g"}),
    ("device_state", {}),
    ("check_report", {"device": "g"}),
    ("check_report", {"verdict": "rejected", "device": "g", "violations": [{"kind": "ltl"}]}),
]


@pytest.mark.parametrize(("stem", "doc"), INVALID, ids=[f"{s}-{i}" for i, (s, _) in
                                                       enumerate(INVALID)])
def test_invalid_documents_are_rejected_by_both(stem: str, doc: dict[str, Any]) -> None:
    assert not VALIDATORS[stem].is_valid(doc)
    with pytest.raises(ValidationError):
        generate.MODELS[stem].model_validate_json(json.dumps(doc))


# ------------------------------------------------------------------ DESIGN.md §5 examples

DESIGN_EXAMPLES: dict[str, dict[str, Any]] = {
    "plan": {
        "device": "generator",
        "initial_state": {"engine": "RUNNING", "load": "ON"},
        "steps": [
            {"action": "toggle", "target": "LOAD_SWITCH", "value": "OFF"},
            {"action": "press", "target": "OFF_BUTTON"},
            {"action": "verify", "condition": "LED_ON == OFF"},
        ],
    },
    "check_report": {
        "verdict": "rejected",
        "device": "generator",
        "violations": [
            {"kind": "ltl", "rule": "stop_requires_load_off", "step": 1,
             "message": "press(OFF_BUTTON) while load == ON",
             "state_before": {"engine": "RUNNING", "load": "ON"},
             "source": {"file": "manuals/generator.md", "lines": [120, 126],
                        "quote": "Switch off the load ..."}},
        ],
    },
    "task": {"device": "generator", "initial_state": {"engine": "RUNNING", "load": "ON"},
             "goal": {"engine": "STOPPED"}},
}


def _kind(doc: dict[str, Any]) -> str | None:
    if "steps" in doc:
        return "plan"
    if "verdict" in doc:
        return "check_report"
    if "goal" in doc:
        return "task"
    return None


def _design_blocks() -> list[dict[str, Any]]:
    """The JSON examples of DESIGN.md, when the shared folder is beside the checkout."""
    for folder in (ROOT / "shared", ROOT.parent / "shared"):
        design = folder / "DESIGN.md"
        if design.is_file():
            text = design.read_text(encoding="utf-8")
            return [json.loads(b) for b in re.findall(r"```json\n(.*?)```", text, re.S)]
    return []


@pytest.mark.parametrize("stem", sorted(DESIGN_EXAMPLES))
def test_design_examples_validate(stem: str) -> None:
    doc = DESIGN_EXAMPLES[stem]
    assert VALIDATORS[stem].is_valid(doc)
    generate.MODELS[stem].model_validate_json(json.dumps(doc))


def test_the_examples_here_are_those_of_design_md() -> None:
    blocks = _design_blocks()
    if not blocks:
        pytest.skip("DESIGN.md is not beside this checkout")
    found = {_kind(b): b for b in blocks if _kind(b)}
    assert found == DESIGN_EXAMPLES
