"""`macoplanner fuzz` and the reference verifier it compares the optimized verifier with."""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

import pytest

from macoplanner.checker.fuzz_check import Checks, rename
from macoplanner.checker.fuzz_gen import PlanSpace
from macoplanner.checker.fuzz_run import explore, hypothesis_seed
from macoplanner.cli import main
from macoplanner.compiler.semantics.compiled import compile_device
from macoplanner.grammar.loader import load_spec
from macoplanner.ir_schema import model as M

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "specs"
DEVICES = ("engine", "generator", "laser", "motor_drive")


@functools.cache
def device(name: str) -> M.Device:
    d = load_spec([SHIPPED]).spec.device(name)
    assert d is not None
    return d


@functools.cache
def checks(name: str) -> Checks:
    return Checks(device(name), compile_device(device(name)))


@functools.cache
def space(name: str) -> PlanSpace:
    return PlanSpace(device(name), checks(name).cd)


# ------------------------------------------------------------------ the verb


def test_fuzz_finds_no_disagreement_on_the_shipped_specs(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    out = tmp_path / "out"
    rc = main(["fuzz", "--specs", str(SHIPPED), "--examples", "300", "-o", str(out)])
    text = capsys.readouterr().out
    for name in DEVICES:
        assert f"{name}: 300 plans" in text
    assert rc == 0, text
    assert text.endswith("1200 plans, 0 failures\n")
    assert not out.exists()  # nothing to write


@pytest.mark.parametrize("name", DEVICES)
def test_both_verifiers_read_an_led_observation(name: str) -> None:
    """A finding of fuzz, shrunk: one LED observation and no steps. The checker reads it as an
    observation that fixes the variables the LED shows; so does the reference."""
    from macoplanner.ir_schema import kinds as K

    for led in (c.name for c in device(name).controls if K.of(c.kind).lamp and c.lit):
        for seen in ("ON", "OFF"):
            plan = {"device": name, "initial_state": {led: seen}, "steps": []}
            failure, opt, _ = checks(name).differential(plan)
            assert failure is None, (plan, failure and failure.message)


def test_an_led_observation_fixes_what_it_pins_down_in_both_verifiers() -> None:
    """LED_AC_OK is lit when battery == ON & engine == RUNNING & voltage_ok: seen lit, it
    pins all three, so the reference starts from them and agrees with the checker."""
    c = checks("generator")
    confirmed = {"compartment_ok": True, "estop_cause_corrected": True,  # facts without default
                 "high_ambient_temp": False, "high_prior_load": False}
    plan = {"device": "generator", "initial_state": {"LED_AC_OK": "ON", **confirmed},
            "steps": []}
    ref, detail = c.reference(plan)
    assert ref.kind == "result" and detail is not None
    assert {k: detail.states[0][k] for k in ("battery", "engine", "voltage_ok")} == \
        {"battery": "ON", "engine": "RUNNING", "voltage_ok": True}
    assert c.differential(plan)[0] is None


def test_a_dark_led_pins_what_its_negation_says(tmp_path: Path) -> None:
    """Found by fuzz on a random device: an LED lit when `engine != CLOSED`, seen dark, pins
    engine == CLOSED in both verifiers (the checker once left the engine unknown)."""
    from macoplanner.grammar.loader import load_spec

    spec = tmp_path / "d.maco"
    spec.write_text("device d {\n  state engine: enum {OPEN, CLOSED} = OPEN\n"
                    "  control LAMP: led { lit when engine != CLOSED }\n"
                    "  rule stay_open = G(engine == OPEN -> X engine == OPEN)\n}\n")
    d = load_spec([str(spec)]).spec.devices[0]
    c = Checks(d, compile_device(d))
    verdicts = {}
    for seen in ("OFF", "ON"):
        plan = {"device": "d", "initial_state": {"LAMP": seen}, "steps": []}
        failure, opt, _ = c.differential(plan)
        assert failure is None, failure.message
        verdicts[seen] = opt.verdict
    assert verdicts == {"OFF": "accepted", "ON": "rejected"}  # CLOSED stays; OPEN must go on


def test_an_unknown_start_value_is_outside_the_reference_not_an_agreement() -> None:
    """LED_ON is lit when battery == ON & (engine == STARTING | engine == RUNNING): seen lit,
    it pins the battery but not the engine, which the default (STOPPED) contradicts, so the
    engine is unknown. The reference has no unknowns: the plan is counted apart."""
    c = checks("generator")
    plan = {"device": "generator", "initial_state": {"LED_ON": "ON"}, "steps": []}
    before = c.unread
    ref, _ = c.reference(plan)
    assert ref.kind == "unknown" and "engine" in ref.message
    assert c.unread == before + 1
    assert c.differential(plan)[0] is None


def test_json_report(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    rc = main(["fuzz", "--specs", str(SHIPPED), "--device", "engine", "--examples", "40",
               "--seed", "7", "--format", "json", "-o", str(tmp_path)])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert doc["seed"] == 7 and doc["failures"] == 0 and doc["written"] == []
    (rep,) = doc["devices"]
    assert rep["device"] == "engine" and rep["plans"] == 40
    assert rep["checks"]["differential"] == 40
    assert rep["accepted"] + rep["rejected"] + rep["input"] + rep["spec"] == 40


def test_unknown_device_and_bad_specs_are_usage_errors(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    assert main(["fuzz", "--specs", str(SHIPPED), "--device", "pump"]) == 2
    assert "no device 'pump'" in capsys.readouterr().err
    bad = tmp_path / "bad.maco"
    bad.write_text("device x {\n  state\n}\n", encoding="utf-8")
    assert main(["fuzz", "--specs", str(bad)]) == 2


def test_a_crash_in_both_verifiers_is_a_failure_not_an_agreement(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from macoplanner.checker.fuzz_check import Outcome

    c = Checks(device("generator"), compile_device(device("generator")))
    crash = Outcome("crash", message="boom")
    monkeypatch.setattr(c, "optimized", lambda _p: crash)
    monkeypatch.setattr(c, "reference", lambda _p: (crash, None))
    plan = {"device": "generator", "initial_state": {}, "steps": []}
    fail, _, _ = c.differential(plan)
    assert fail is not None and fail.check == "differential"


def _assert_one_minimal(c: Checks, doc: dict[str, Any]) -> None:
    """Shrunk: leaving out any one step loses the failure or turns it into another."""
    fail = c.differential(doc)[0]
    assert fail is not None, doc
    for i in range(len(doc["steps"])):
        smaller = {**doc, "steps": doc["steps"][:i] + doc["steps"][i + 1:]}
        other = c.differential(smaller)[0]
        assert other is None or other.key != fail.key, (i, doc)


def test_a_planted_bug_is_found_and_shrunk(monkeypatch: pytest.MonkeyPatch,
                                          tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """The optimized verifier stops reporting safety clauses: fuzz must notice, and write
    minimal plans that show it."""
    from macoplanner.compiler.semantics import rollout
    from macoplanner.compiler.semantics.plans import load_plan

    monkeypatch.setattr(rollout, "_safety", lambda *a, **k: None)
    out = tmp_path / "found"
    rc = main(["fuzz", "--specs", str(SHIPPED), "--device", "generator", "--examples", "200",
               "-o", str(out)])
    text = capsys.readouterr().out
    assert rc == 1
    assert "FAIL differential: " in text and "only the reference reports safety" in text
    plans = sorted(out.glob("generator-*.plan.json"))
    assert plans and len(plans) == len(sorted(out.glob("generator-*[0-9].json")))
    c = checks("generator")
    planted = 0
    for p in plans:
        plan, _ = load_plan(p)  # a valid plan.json
        doc = plan.model_dump(exclude_none=True)
        info = json.loads(p.with_name(p.name.replace(".plan.json", ".json")).read_text())
        assert info["check"] == "differential" and info["original_plan"]["device"] == \
            "generator"
        assert len(doc["steps"]) <= len(info["original_plan"]["steps"])
        _assert_one_minimal(c, doc)
        opt, (ref, _) = c.optimized(doc), c.reference(doc)
        assert opt.signature() != ref.signature()
        missing = ref.triples - opt.triples
        assert missing and all(k == "safety" for k, _, _ in missing)
        planted += 1
    assert planted


def test_a_crash_is_found_and_shrunk_to_the_step_that_causes_it(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    """The optimized verifier crashes on any plan that rotates something: fuzz must report a
    failure (exit 1) and shrink it to that one step, from the default start state."""
    from macoplanner.checker.verify import Verifier

    run = Verifier.run

    def crashing(self: Verifier, plan: Any, *a: Any, **k: Any) -> Any:
        if any(s.get("action") == "rotate" for s in plan["steps"]):
            raise ZeroDivisionError("planted")
        return run(self, plan, *a, **k)

    monkeypatch.setattr(Verifier, "run", crashing)
    out = tmp_path / "found"
    rc = main(["fuzz", "--specs", str(SHIPPED), "--device", "motor_drive", "--examples",
               "100", "--format", "json", "-o", str(out)])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 1 and doc["devices"][0]["failed"]["differential"] > 0
    crashes = []
    for p in doc["written"]:
        info = json.loads(Path(p.replace(".plan.json", ".json")).read_text())
        if info["optimized"]["outcome"] == "crash":
            crashes.append(json.loads(Path(p).read_text()))
    assert crashes
    # The crash alone shrinks to one rotate from the default state (with the facts declared
    # without a default confirmed, which the reference needs); a crash together with
    # something else (a step the reference refuses as input) keeps what shows that too.
    facts = {s.name for s in device("motor_drive").states if s.unknown_default}
    assert any(set(plan["initial_state"]) <= facts and [s["action"] for s in plan["steps"]]
               == ["rotate"] for plan in crashes), crashes
    c = checks("motor_drive")
    for plan in crashes:
        _assert_one_minimal(c, plan)


def _drawn(name: str, seed: int, n: int) -> list[dict[str, Any]]:
    from macoplanner.checker.fuzz_strategies import plans

    out: list[dict[str, Any]] = []
    explore(plans(space(name)), n, hypothesis_seed(seed, name), out.append)
    return out


def test_same_seed_same_plans() -> None:
    first = _drawn("laser", 3, 60)
    assert len(first) == 60
    assert first == _drawn("laser", 3, 60)
    assert first != _drawn("laser", 4, 60)


# ------------------------------------------------------------------ the reference verifier


def _spec_test_plans(name: str) -> list[dict[str, Any]]:
    from macoplanner.compiler.semantics.abstraction import abstract
    from macoplanner.compiler.semantics.abstraction import given_document as given
    from macoplanner.compiler.semantics.plans import normalize_call
    from macoplanner.compiler.semantics.procedures import instantiate

    d = device(name)
    g = space(name)
    out = []
    for t in d.tests:
        state = given(t)
        if t.run is not None:
            x0 = abstract(g.cd, state)
            acts = instantiate(g.linked, d, t.run, list(x0.values)).actions
        else:
            acts = [normalize_call(g.linked, s) for s in t.steps]
        out.append(g.plan(state, [g.step_of(a) for a in acts]))
    return out


@pytest.mark.parametrize("name", DEVICES)
def test_reference_agrees_on_every_spec_test(name: str) -> None:
    c = checks(name)
    plans = _spec_test_plans(name)
    assert plans
    for plan in plans:
        failure, _, _ = c.differential(plan)
        assert failure is None, (plan, failure and failure.message)


def test_reference_reports_what_the_docs_say() -> None:
    """TG-03's first hazard from the manual: OFF under load (rule, clause and FSM)."""
    c = checks("generator")
    confirmed = {"compartment_ok": True, "estop_cause_corrected": True,  # facts without default
                 "high_ambient_temp": False, "high_prior_load": False}
    plan = {"device": "generator",
            "initial_state": {"engine": "RUNNING", "load": "ON", **confirmed},
            "steps": [{"action": "press", "target": "OFF_BUTTON"}]}
    ref = c.ref.run(plan)
    assert ref.verdict == "rejected"
    assert ("ltl", "switch_off_load_first_then_press_off", 1) in ref.triples()
    assert ("safety", "stop_requires_load_off", 1) in ref.triples()
    assert ("fsm", "generator_modes", 1) in ref.triples()
    assert c.optimized(plan).triples == ref.triples()


# ------------------------------------------------------------------ renaming


def test_renaming_writes_the_same_quantities_in_other_units() -> None:
    cd = checks("generator").cd
    plan = {"device": "generator", "initial_state": {"unloaded_run_s": 300.0,
                                                     "engine": "RUNNING"},
            "steps": []}
    renamed = rename(plan, cd)
    assert renamed is not None
    assert renamed["initial_state"] == {"unloaded_run_s": "5 min", "engine": "RUNNING"}
    assert rename({"device": "generator", "initial_state": {}, "steps": []}, cd) is None
    cd = checks("motor_drive").cd
    knob = {"device": "motor_drive", "initial_state": {}, "steps": [
        {"action": "rotate", "target": "SPEED_KNOB", "value": 25.0, "unit": "Hz"}]}
    step = rename(knob, cd)["steps"][0]  # type: ignore[index]
    assert step["unit"] != "Hz" and cd.units.convert(step["value"], step["unit"], "Hz") == 25


# ------------------------------------------------------------------ a known difference

# An effect result outside a parameter's interval, where the variable already holds that value
# (the default 0 lies in the variable's range but not in the parameter's, and Abs() checks
# only the range). docs/spec-language.md: a parameter "constrains every value given to it
# (rotate value, effect result)".
TOY = """device toy {
  manual m "toy.md"
  state level: number [0, 100] = 0 @m:1
  control BTN: button { at 10, 10 mm  size 10 mm } @m:1
  action press(BTN) { set level = 0 } @m:1
  parameter level_sp: [10, 90] for level @m:2
}
"""
PRESS = [{"action": "press", "target": "BTN"}]


def _toy(tmp_path: Path) -> tuple[M.Device, Any]:
    from checker_support import compile_text

    cd = compile_text(tmp_path, TOY)
    d = load_spec([tmp_path / "toy.maco"]).spec.device("toy")
    assert d is not None
    return d, cd


def test_reference_checks_every_effect_result(tmp_path: Path) -> None:
    from macoplanner.checker.reference import ReferenceVerifier
    from macoplanner.grammar.parser import parse_condition

    d, _ = _toy(tmp_path)
    ref = ReferenceVerifier(d, parse_condition)
    for initial in ({}, {"level": 50}):
        plan = {"device": "toy", "initial_state": initial, "steps": PRESS}
        assert ref.run(plan).triples() == {("parameter", "level_sp", 1)}


def test_optimized_checks_effect_results_that_change_nothing(tmp_path: Path) -> None:
    from checker_support import run_compiled

    _, cd = _toy(tmp_path)
    assert run_compiled(cd, PRESS).verdict == "rejected"


# A number rotated on a positional control is the pointer angle (docs/spec-language.md,
# "Angles"): both verifiers take a unitless one in the angles' unit, land on the position whose
# detent holds it, and reject an angle between detents.
TURN = """device toy {
  manual m "toy.md"
  control DIAL: selector {LOW, HIGH} {
    at 10, 10 mm  size 10 mm  rotation 0 .. 90  positions LOW at 0, HIGH at 90
  } @m:1
}
"""
TURN_PLAN = [{"action": "rotate", "target": "DIAL", "value": 90}]
BETWEEN_PLAN = [{"action": "rotate", "target": "DIAL", "value": 45}]


def test_reference_turns_a_unitless_rotation(tmp_path: Path) -> None:
    from checker_support import compile_text
    from macoplanner.checker.reference import ReferenceVerifier
    from macoplanner.grammar.parser import parse_condition

    compile_text(tmp_path, TURN)
    d = load_spec([tmp_path / "toy.maco"]).spec.device("toy")
    assert d is not None
    ref = ReferenceVerifier(d, parse_condition)
    res = ref.run({"device": "toy", "steps": TURN_PLAN})
    assert res.accepted and res.states[-1] == {"DIAL": "HIGH"}
    res = ref.run({"device": "toy", "steps": BETWEEN_PLAN})
    assert res.triples() == {("parameter", "detent:DIAL", 1)} and res.stopped == 1


def test_optimized_turns_a_unitless_rotation(tmp_path: Path) -> None:
    """Found by fuzz: the checker used to refuse the number unless the range had a unit."""
    from checker_support import compile_text, run_compiled

    cd = compile_text(tmp_path, TURN)
    res = run_compiled(cd, TURN_PLAN)
    dial = cd.symbols.controls["DIAL"].slot
    assert res.accepted and dial is not None and res.rollout.final[dial] == "HIGH"
    res = run_compiled(cd, BETWEEN_PLAN)
    assert {(f.kind, f.rule, f.step) for f in res.findings} == {("parameter", "detent:DIAL", 1)}


# ------------------------------------------------------------------ the soundness classes


def test_the_reference_refuses_an_observation_the_given_values_contradict() -> None:
    """LED_AC_OK is lit when battery == ON & engine == RUNNING & voltage_ok: seen lit with
    the battery given OFF, the document contradicts itself whatever the engine is. The
    checker refuses it (E105), and so does the reference, independently: the plan is
    compared, not set aside as outside the reference."""
    c = checks("generator")
    confirmed = {"compartment_ok": True, "estop_cause_corrected": True}
    contradicted = {"LED_AC_OK": "ON", "battery": "OFF", **confirmed}
    open_ = {"LED_ON": "ON", **confirmed}  # lit needs a running engine: unknown, not refuted
    outcomes = {}
    for name, state in (("contradicted", contradicted), ("open", open_)):
        plan = {"device": "generator", "initial_state": state, "steps": []}
        before = c.unread
        ref, _ = c.reference(plan)
        outcomes[name] = (c.optimized(plan).kind, ref.kind, c.unread - before)
        assert c.differential(plan)[0] is None
    assert outcomes == {"contradicted": ("input", "input", 0), "open": ("result", "unknown", 1)}


def test_both_refuse_a_bound_control_and_its_variable_given_apart() -> None:
    c = checks("generator")
    plan = {"device": "generator", "initial_state": {"LOAD_SWITCH": "ON", "load": "OFF"},
            "steps": []}
    assert (c.optimized(plan).kind, c.reference(plan)[0].kind) == ("input", "input")


def test_an_accepted_plan_with_unknown_facts_must_hold_for_every_value_of_them(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Planted: the checker accepts a plan that presses ESTOP with compartment_ok left
    unknown. The reference cannot read the plan as given, but judges it with each value of
    the fact; one of them rejects it (press(ESTOP) is for emergencies only): a failure."""
    from macoplanner.checker.fuzz_check import Outcome

    c = Checks(device("generator"), compile_device(device("generator")))
    monkeypatch.setattr(c, "optimized", lambda _p: Outcome("result", "accepted"))
    plan = {"device": "generator", "initial_state": {"estop_cause_corrected": True},
            "steps": [{"action": "press", "target": "ESTOP"}]}
    fail, _, _ = c.differential(plan)
    assert fail is not None and "reference rejected with compartment_ok" in fail.message
    empty = {"device": "generator", "initial_state": {"estop_cause_corrected": True},
             "steps": []}
    assert c.differential(empty)[0] is None  # accepted whatever the compartment is


def _fuzz_messages(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    rc = main(["fuzz", "--specs", str(SHIPPED), *argv])
    return rc, capsys.readouterr().out


def _found(name: str, examples: int) -> list[str]:
    """The differential failures fuzz's first pass meets on `examples` plans (no shrinking:
    finding a planted bug within the budget is what is tested here)."""
    from macoplanner.checker.fuzz_run import examine
    from macoplanner.checker.fuzz_strategies import cases

    c = Checks(device(name), compile_device(device(name)))
    out: list[str] = []
    explore(cases(space(name)), examples, hypothesis_seed(0, name),
            lambda case: out.extend(f.message for f in examine(c, case)
                                    if f.check == "differential"))
    return out


def test_a_reference_that_ignores_detents_is_found(monkeypatch: pytest.MonkeyPatch) -> None:
    """Planted: the reference lands every angle on the nearest position. The angle mutation
    turns the motor drive's selectors between their detents: fuzz must notice."""
    from macoplanner.checker.reference.model import Model

    def nearest(self: Model, c: M.Control, angle: float) -> tuple[str | None, str | None]:
        assert c.angles is not None
        return min(c.angles.pairs, key=lambda p: abs(p[1] - angle))[0], None

    monkeypatch.setattr(Model, "pointer", nearest)
    found = _found("motor_drive", 100)
    assert any("only the optimized verifier reports parameter detent:" in m
               or "only the optimized verifier reports parameter rotation:" in m
               for m in found), found


def test_a_reference_that_ignores_only_when_is_found(monkeypatch: pytest.MonkeyPatch
                                                     ) -> None:
    """Planted: the reference skips the safety clauses `only when` derives. The emergency
    mutation presses the generator's ESTOP outside an emergency: fuzz must notice."""
    from macoplanner.checker.reference.verifier import ReferenceVerifier

    check = ReferenceVerifier.check_safety

    def blind(self: ReferenceVerifier, *a: Any) -> None:
        kept = self.device
        self.device = kept.model_copy(update={"safety": tuple(
            k for k in kept.safety if not k.name.endswith("_only_when"))})
        try:
            check(self, *a)
        finally:
            self.device = kept

    monkeypatch.setattr(ReferenceVerifier, "check_safety", blind)
    found = _found("generator", 100)
    assert any("only the optimized verifier reports safety press_ESTOP" in m
               for m in found), found


def test_the_report_counts_each_mutation(capsys: pytest.CaptureFixture[str],
                                         tmp_path: Path) -> None:
    rc, text = _fuzz_messages(["--device", "laser", "--examples", "60", "--format", "json",
                               "-o", str(tmp_path)], capsys)
    (rep,) = json.loads(text)["devices"]
    assert rc == 0 and set(rep["mutations"]) == {"angle", "emergency", "fact", "timer"}
    assert all(0 < n <= 60 for n in rep["mutations"].values()), rep["mutations"]
    assert rep["checks"]["detent"] > 0 and rep["failed"]["detent"] == 0
