"""The input contract of plan, task, state and device-memory documents (docs/formats.md):
hostile input — non-finite numbers, repeated keys, contradictions, deep nesting — is exit 2
with a position, never a verdict (exit 0) and never a crash (exit 3)."""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from checker_support import FIXTURES, compiled
from macoplanner.cli import main
from macoplanner.compiler.semantics.abstraction import abstract
from macoplanner.compiler.semantics.plans import MAX_BYTES, InputError, parse_json, read_json
from macoplanner.compiler.semantics.values import UNKNOWN
from strategies import examples

PLAN = {"device": "generator",
        "initial_state": {"engine": "RUNNING", "load": "ON", "voltage_ok": True},
        "steps": [{"action": "toggle", "target": "LOAD_SWITCH", "value": "OFF"},
                  {"action": "press", "target": "OFF_BUTTON"},
                  {"action": "wait", "seconds": 5},
                  {"action": "verify", "condition": "LED_ON == OFF"}]}
STATE = {"engine": "RUNNING", "load": "ON", "voltage_ok": True, "unloaded_run_s": "10 s"}
MEMORY = {"format": "device-memory", "device": "generator", "mode": "RUNNING_WITH_LOAD",
          "control_states": {"LOAD_SWITCH": "ON", "LED_AC_OK": "ON"},
          "parameters": {"unloaded_run_s": 10.0},
          "confidence": {"LOAD_SWITCH": 0.9}, "timestamp": {"LOAD_SWITCH": 9.0}, "now": 10.0}


@pytest.fixture(autouse=True)
def _cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MACOPLANNER_CACHE_DIR", str(tmp_path / "cache"))


def _check(tmp: Path, plan: str, state: str | None = None, *extra: str) -> tuple[int, str]:
    (tmp / "plan.json").write_text(plan, encoding="utf-8")
    args = ["check", str(tmp / "plan.json"), "--specs", str(FIXTURES), *extra]
    if state is not None:
        (tmp / "state.json").write_text(state, encoding="utf-8")
        args += ["--state", str(tmp / "state.json")]
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        rc = main(args)
    return rc, err.getvalue()


def test_the_unharmed_documents_are_accepted(tmp_path: Path) -> None:
    """The property below starts from these: each is usable, so exit 2 is the harm's."""
    assert _check(tmp_path, json.dumps(PLAN))[0] == 0
    assert _check(tmp_path, json.dumps(PLAN), json.dumps(STATE))[0] == 0
    assert _check(tmp_path, json.dumps(PLAN), json.dumps(MEMORY))[0] == 0


# ------------------------------------------------------------------ one case each


@pytest.mark.parametrize(("text", "code", "where"), [
    ('{"a": NaN}', "E100", (1, 2)),  # a member is located at its key, as everywhere
    ('{"a": [1, -Infinity]}', "E100", (1, 11)),
    ('{"a": 1e999}', "E101", (1, 2)),
    ('{"steps": [1],\n "steps": []}', "E101", (2, 2)),
    ('{"a": {"b": 1, "b": 1}}', "E101", (1, 16)),
    ("[" * 40 + "]" * 40, "E100", None),
    ("[" * 100_000 + "]" * 100_000, "E100", None),
])
def test_hostile_json_is_an_error_with_its_position(text: str, code: str,
                                                    where: tuple[int, int] | None) -> None:
    with pytest.raises(InputError) as e:
        parse_json(text, "doc.json")
    d = e.value.diagnostics[0]
    assert d.code == code
    if where is not None:
        assert (d.line, d.column) == where


def test_an_oversized_file_is_refused_before_it_is_read(tmp_path: Path) -> None:
    big = tmp_path / "big.json"
    with big.open("w") as f:
        f.write('{"device": "generator", "steps": [], "x": "' + "a" * MAX_BYTES + '"}')
    with pytest.raises(InputError) as e:
        read_json(big)
    assert "larger than 16 MiB" in e.value.diagnostics[0].message


@pytest.mark.parametrize(("doc", "code", "needle"), [
    ({"LOAD_SWITCH": "ON", "load": "OFF"}, "E105", "LOAD_SWITCH and load both give load"),
    ({"load": None, "LOAD_SWITCH": "ON"}, "E105", "(null and 'ON')"),
    ({"voltage_ok": False, "LED_AC_OK": "ON"}, "E105", "voltage_ok = false (voltage_ok)"),
    ({"mode": "RUNNING_WITH_LOAD"}, "E104", "unknown state variable or control 'mode'"),
    ({"now": 5}, "E104", "'now'"),
    ({"unloaded_run_s": "inf s"}, "E105", "not 'inf s'"),
    ({"unloaded_run_s": "nan s"}, "E105", "not 'nan s'"),
    ({"unloaded_run_s": "1e999 s"}, "E105", "not '1e999 s'"),
    ({"unloaded_run_s": "1e308 h"}, "E105", "not a finite number"),
    ({**MEMORY, "confidence": 1.5}, "E101", "less than or equal to 1"),
    ({**MEMORY, "confidence": {"LOAD_SWITCH": -0.1}}, "E101", "greater than or equal to 0"),
    ({**MEMORY, "timestamp": {"LOAD_SWITCH": 11.0}}, "E105", "after now (10)"),
    ({k: v for k, v in MEMORY.items() if k != "now"}, "E101", "needs the reference time"),
    ({**MEMORY, "verification_status": "ok"}, "E101", "'verified' or 'failed'"),
    ({**MEMORY, "format": "memory"}, "E101", "device-memory"),
    ({**MEMORY, "control_states": {"LOAD_SWITCH": "ON"}, "parameters": {"load": "OFF"}},
     "E105", "control_states.LOAD_SWITCH and parameters.load"),
])
def test_contradictions_and_hostile_values_in_a_state(tmp_path: Path, doc: dict, code: str,
                                                      needle: str) -> None:
    rc, err = _check(tmp_path, json.dumps(PLAN), json.dumps(doc))
    assert rc == 2
    assert f"error[{code}]" in err and needle in err, err


def test_a_plan_with_two_keys_for_one_variable_or_a_non_finite_quantity(tmp_path: Path) -> None:
    bad = {**PLAN, "initial_state": {**PLAN["initial_state"], "LOAD_SWITCH": "OFF"}}
    rc, err = _check(tmp_path, json.dumps(bad))
    assert rc == 2 and "initial_state.load and initial_state.LOAD_SWITCH" in err
    drive = {"device": "motor_drive", "initial_state": {"power": "ON"},
             "steps": [{"action": "rotate", "target": "SPEED_KNOB", "value": "inf Hz"}]}
    assert _check(tmp_path, json.dumps(drive))[0] == 2


def test_a_deeply_nested_condition_is_an_error_not_a_crash(tmp_path: Path) -> None:
    for n in (65, 500, 5000):
        plan = {**PLAN, "steps": [{"action": "verify", "condition": "!" * n + "LED_ON == OFF"}]}
        rc, err = _check(tmp_path, json.dumps(plan))
        assert rc == 2 and "nested deeper than 64 levels" in err, err
    plan = {**PLAN, "steps": [{"action": "verify", "condition": "!!LED_ON == ON"}]}
    assert _check(tmp_path, json.dumps(plan))[0] == 0


def test_staleness_takes_the_reference_time_from_the_document_or_the_option(
        tmp_path: Path) -> None:
    mem = {k: v for k, v in MEMORY.items() if k != "now"}
    assert _check(tmp_path, json.dumps(PLAN), json.dumps(mem), "--now", "10")[0] == 0
    cd = compiled("generator")
    a = abstract(cd, {}, mem, now=20.0)
    assert a.values[cd.symbols.slot_index["load"]] is UNKNOWN
    assert a.reasons["load"] == "stale: the reading is 11.0 s old"
    rc, err = _check(tmp_path, json.dumps(PLAN), json.dumps(MEMORY), "--now", "20")
    assert rc == 2 and "but 20 was given (--now)" in err, err
    assert _check(tmp_path, json.dumps(PLAN), json.dumps(mem), "--now", "nan")[0] == 2


def test_a_doubted_reading_wins_over_a_trusted_one_in_either_order() -> None:
    cd = compiled("generator")
    load = cd.symbols.slot_index["load"]
    for order in ((("LOAD_SWITCH", "OFF"), ("load", "OFF")),
                  (("load", "OFF"), ("LOAD_SWITCH", "OFF"))):
        mem = {"format": "device-memory", "control_states": dict(order),
               "timestamp": {"LOAD_SWITCH": 0.0, "load": 10.0}, "now": 10.0}
        assert abstract(cd, {}, mem).values[load] is UNKNOWN
    mem = {"format": "device-memory", "control_states": {"LOAD_SWITCH": "OFF"},
           "verification_status": "failed"}
    assert abstract(cd, {}, mem).values[load] is UNKNOWN


def test_values_an_observation_pins_are_kept_for_the_written_plan() -> None:
    cd = compiled("generator")
    a = abstract(cd, {}, {"format": "device-memory", "mode": "RUNNING_NO_LOAD"})
    engine = cd.symbols.slot_index["engine"]
    assert engine in a.fixed and a.values[engine] == "RUNNING"


# ------------------------------------------------------------------ the property


@dataclass(frozen=True)
class Raw:
    """JSON text written as is (NaN, 1e999, a deep nest)."""

    text: str


@dataclass(frozen=True)
class Twice:
    """An object whose key `key` is written a second time, with `value`."""

    obj: dict[str, Any]
    key: str
    value: Any


def _dump(o: Any) -> str:
    if isinstance(o, Raw):
        return o.text
    if isinstance(o, Twice):
        body = [f"{json.dumps(k)}: {_dump(v)}" for k, v in o.obj.items()]
        body.append(f"{json.dumps(o.key)}: {_dump(o.value)}")
        return "{" + ", ".join(body) + "}"
    if isinstance(o, dict):
        return "{" + ", ".join(f"{json.dumps(k)}: {_dump(v)}" for k, v in o.items()) + "}"
    if isinstance(o, list):
        return "[" + ", ".join(_dump(v) for v in o) + "]"
    return json.dumps(o)


def _places(o: Any, path: tuple = ()) -> list[tuple]:
    """Every path inside `o` (the root included)."""
    out = [path]
    if isinstance(o, dict):
        for k, v in o.items():
            out += _places(v, (*path, k))
    elif isinstance(o, list):
        for i, v in enumerate(o):
            out += _places(v, (*path, i))
    return out


def _replace(o: Any, path: tuple, new: Any) -> Any:
    if not path:
        return new
    head, rest = path[0], path[1:]
    if isinstance(o, dict):
        return {k: _replace(v, rest, new) if k == head else v for k, v in o.items()}
    return [_replace(v, rest, new) if i == head else v for i, v in enumerate(o)]


def _at(o: Any, path: tuple) -> Any:
    for p in path:
        o = o[p]
    return o


NON_FINITE = st.sampled_from(["NaN", "Infinity", "-Infinity", "1e999", "-1e999", "1E400"])
QUANTITIES = st.sampled_from(["inf s", "nan Hz", "-inf degC", "1e999 V", "Infinity s",
                              "NaN", "inf"])


@st.composite
def hostile(draw: st.DrawFn, doc: Any) -> str:
    """`doc` as JSON text with one harm done to it."""
    places = _places(doc)
    harm = draw(st.sampled_from(["non-finite", "twice", "deep", "quantity"]))
    if harm == "twice":
        objects = [p for p in places if isinstance(_at(doc, p), dict) and _at(doc, p)]
        path = draw(st.sampled_from(objects))
        obj = _at(doc, path)
        key = draw(st.sampled_from(sorted(obj)))
        same = draw(st.booleans())
        value = obj[key] if same else draw(st.none() | st.integers() | st.text(max_size=3))
        return _dump(_replace(doc, path, Twice(obj, key, value)))
    leaves = [p for p in places if p and not isinstance(_at(doc, p), dict | list)]
    path = draw(st.sampled_from(leaves))
    if harm == "non-finite":
        return _dump(_replace(doc, path, Raw(draw(NON_FINITE))))
    if harm == "deep":
        n = draw(st.integers(33, 3000))
        return _dump(_replace(doc, path, Raw("[" * n + "1" + "]" * n)))
    return _dump(_replace(doc, path, draw(QUANTITIES)))


_TMP = Path(tempfile.mkdtemp(prefix="input-contract-"))


@settings(max_examples=examples(1_000),
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.sampled_from(["plan", "state", "memory"]).flatmap(
    lambda which: st.tuples(st.just(which), hostile({"plan": PLAN, "state": STATE,
                                                     "memory": MEMORY}[which]))))
def test_hostile_documents_are_never_accepted_and_never_crash(case: tuple[str, str]) -> None:
    which, text = case
    rc, err = (_check(_TMP, text) if which == "plan"
               else _check(_TMP, json.dumps(PLAN), text))
    assert rc == 2, (text[:300], err[-500:])
    assert "error[E1" in err
