"""JSON Schemas: committed = generated, and schema and pydantic agree on what is valid.

Round trips: random documents (tests/strategies.py) → JSON → valid under the committed
schema → parsed back equal. Invalid documents (unknown keys, wrong types, missing fields) are
rejected by both. The annotated examples of docs/formats.md validate, and the documents a
user writes among them are usable on the shipped specs.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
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
    ("device_memory", {"format": "device-memory", "control_states": {"A": {"x": 1}}}),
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


# ------------------------------------------------------------------ docs/formats.md examples

FORMATS = ROOT / "docs" / "formats.md"
SPECS = ROOT / "specs"
_ANNOTATION = re.compile(r"<!-- schema: ([a-z_]+)((?:; [a-z]+: [^;\s]+)*) -->")


@dataclass(frozen=True)
class Block:
    """A JSON example of docs/formats.md marked `<!-- schema: NAME[; key: value]... -->`."""

    line: int  # 1-based line of the annotation
    stem: str
    options: dict[str, str]
    text: str


def formats_blocks(text: str) -> list[Block]:
    """Every annotated block: the annotation line is just before a ```json fence."""
    lines = text.splitlines()
    out = []
    for i, raw in enumerate(lines):
        if not raw.lstrip().startswith("<!-- schema"):
            continue
        m = _ANNOTATION.fullmatch(raw.strip())
        assert m, f"formats.md:{i + 1}: malformed annotation {raw.strip()!r}"
        assert i + 1 < len(lines) and lines[i + 1] == "```json", \
            f"formats.md:{i + 1}: the annotation is not followed by a ```json fence"
        end = next((j for j in range(i + 2, len(lines)) if lines[j] == "```"), None)
        assert end is not None, f"formats.md:{i + 2}: unterminated code block"
        options = dict(o.split(": ", 1) for o in m.group(2).split("; ")[1:])
        out.append(Block(i + 1, m.group(1), options, "\n".join(lines[i + 2:end])))
    return out


BLOCKS = formats_blocks(FORMATS.read_text(encoding="utf-8"))
NAMED = {b.options["file"]: b for b in BLOCKS if "file" in b.options}


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("cache")


def _check_exit(plan: Path, state: Path | None, capsys: pytest.CaptureFixture[str]) -> int:
    from macoplanner.cli import main

    rc = main(["check", str(plan), "--specs", str(SPECS),
               *(["--state", str(state)] if state else [])])
    capsys.readouterr()
    return rc


def block_problems(block: Block, tmp: Path, capsys: pytest.CaptureFixture[str]) -> list[str]:
    """Why an example cannot stand: not JSON, not valid under its schema or its model, or —
    for the documents a user writes — not usable on the shipped specs (exit 2)."""
    try:
        doc = json.loads(block.text)
    except json.JSONDecodeError as e:
        return [f"not JSON: {e}"]
    if block.stem not in VALIDATORS:
        return [f"no schema named {block.stem!r} (schemas: {', '.join(sorted(VALIDATORS))})"]
    problems = [f"{block.stem} schema: {'/'.join(map(str, e.absolute_path))}: {e.message}"
                for e in VALIDATORS[block.stem].iter_errors(doc)]
    try:
        generate.MODELS[block.stem].model_validate_json(block.text)
    except ValidationError as e:
        problems.append(f"{block.stem} model: {e}")
    if problems:
        return problems
    path = tmp / block.options.get("file", f"{block.stem}-{block.line}.json")
    path.write_text(block.text, encoding="utf-8")
    if block.stem == "plan":
        rc = _check_exit(path, None, capsys)
        if rc not in (0, 1):
            problems.append(f"`macoplanner check` on the shipped specs exits {rc}")
    elif block.stem in ("device_state", "device_memory"):
        name = block.options.get("plan")
        if name is None:
            problems.append("a state document names the plan to check it with (plan: FILE)")
        else:
            plan = tmp / name
            if name in NAMED:
                plan.write_text(NAMED[name].text, encoding="utf-8")
            else:
                plan = ROOT / name
            rc = _check_exit(plan, path, capsys)
            if rc not in (0, 1):
                problems.append(f"`macoplanner check {name} --state` exits {rc}")
    elif block.stem == "task":
        from macoplanner.compiler.pddl import inputs
        from macoplanner.grammar.diagnostics import UnusableInput

        try:
            inputs.load([str(SPECS)], str(path))
        except UnusableInput as e:
            problems.append(f"the task cannot be used: {e}")
    return problems


@pytest.mark.parametrize("block", BLOCKS, ids=[f"{b.stem}-line{b.line}" for b in BLOCKS])
def test_formats_md_examples_are_valid_and_usable(
        block: Block, tmp_path: Path, cache_dir: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MACOPLANNER_CACHE_DIR", str(cache_dir))
    assert block_problems(block, tmp_path, capsys) == []


def test_formats_md_annotates_every_kind_of_document() -> None:
    kinds = {b.stem for b in BLOCKS}
    assert {"plan", "task", "device_state", "device_memory", "check_report"} <= kinds
    assert sum(b.stem == "plan" for b in BLOCKS) >= 2


def test_formats_md_links_resolve() -> None:
    text = FORMATS.read_text(encoding="utf-8")
    targets = re.findall(r"\]\((\.\./[^)#]+)\)", text)
    assert targets
    missing = [t for t in targets if not (FORMATS.parent / t).is_file()]
    assert missing == []
    for stem in ("plan", "task", "device_state", "device_memory", "check_report"):
        assert f"../src/macoplanner/ir_schema/schemas/{stem}.json" in targets


@pytest.mark.parametrize(("stem", "old", "new"), [
    ("plan", '"OFF_BUTTON"', '"OFF_BUTON"'),  # unknown control: usable schema, exit 2
    ("plan", '"action": "press"', '"action": "push"'),  # not in the schema
    ("task", '"goal"', '"aim"'),  # schema: missing goal, unknown key
    ("task", '"engine"', '"engin"'),  # unknown state variable: exit 2
    ("device_memory", '"mode": "RUNNING_NO_LOAD"', '"mode": "RUNNING_NO_LAOD"'),  # E104
    ("check_report", '"verdict": "accepted"', '"verdict": "fine"'),
])
def test_a_broken_example_is_caught(stem: str, old: str, new: str, tmp_path: Path,
                                    cache_dir: Path, capsys: pytest.CaptureFixture[str],
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MACOPLANNER_CACHE_DIR", str(cache_dir))
    block = next(b for b in BLOCKS if b.stem == stem and old in b.text)
    broken = Block(block.line, stem, block.options, block.text.replace(old, new, 1))
    assert block_problems(broken, tmp_path, capsys) != []


def test_malformed_annotations_are_refused() -> None:
    with pytest.raises(AssertionError, match="malformed"):
        formats_blocks("<!-- schema plan -->\n```json\n{}\n```\n")
    with pytest.raises(AssertionError, match="not followed"):
        formats_blocks("<!-- schema: plan -->\n\n```json\n{}\n```\n")
    [b] = formats_blocks("<!-- schema: task; plan: a.json -->\n```json\n{}\n```\n")
    assert (b.stem, b.options, b.text) == ("task", {"plan": "a.json"}, "{}")
