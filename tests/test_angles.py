"""Angles on positional controls: a numeric rotate means the position the pointer lands on.

Every way of writing one physical act (toggle, rotate to a name, rotate by an angle in any
angle unit) must reach the same rules; an angle between detents or past the rotation range is
a violation, never "the setting stays where it was"; a number on a positional control whose
spec gives no angles is unusable input (exit 2).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from checker_support import SHIPPED, compile_text, compiled, ir, rules_at, run, run_compiled, step
from macoplanner.checker.reference import ReferenceVerifier
from macoplanner.cli import main
from macoplanner.compiler.lint.checks import static_checks
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.patterns import match_bits
from macoplanner.compiler.semantics.plans import InputError, normalize_one
from macoplanner.grammar.loader import load_spec
from macoplanner.grammar.parser import parse_condition

# The motor drive's facts without a default, confirmed: guard, enclosure, no fault cause.
FACTS = {"guard_fitted": True, "enclosure_closed": True, "estop_cause_removed": True,
         "fault_cause": False}
RUNNING_FWD = {"power": "ON", "direction": "FWD", "running": True, "source": "PANEL", **FACTS}
REV_FORMS = [step("toggle", "DIRECTION", "REV"), step("rotate", "DIRECTION", "REV"),
             step("rotate", "DIRECTION", -45, unit="deg"),
             step("rotate", "DIRECTION", "-45 deg"),
             step("rotate", "DIRECTION", -0.785398163397448, unit="rad")]


def _shipped(steps: list[dict], initial: dict) -> tuple[set, set]:
    """(optimized, reference) (kind, rule, step) triples of a motor_drive plan."""
    plan = {"device": "motor_drive", "initial_state": initial, "steps": steps}
    opt = rules_at(run("motor_drive", steps, initial, folder=SHIPPED))
    ref = ReferenceVerifier(ir("motor_drive", SHIPPED), parse_condition).run(plan)
    return opt, set(ref.triples())


def test_a_reversal_by_angle_under_power_is_rejected() -> None:
    """The issue's case: -90 deg is past REV's end stop; -45 deg is REV itself."""
    opt, ref = _shipped([step("rotate", "DIRECTION", -90, unit="deg")], RUNNING_FWD)
    assert opt == ref == {("parameter", "rotation:DIRECTION", 1)}
    opt, ref = _shipped([step("rotate", "DIRECTION", -45, unit="deg")], RUNNING_FWD)
    assert ("ltl", "drive_direction_mutual_exclusion", 1) in opt
    assert ("safety", "direction_change_only_at_rest", 1) in opt
    assert opt == ref


@pytest.mark.parametrize("form", REV_FORMS[1:], ids=lambda s: f"{s['action']}-{s['value']}")
def test_every_form_of_one_act_reaches_the_same_rules(form: dict) -> None:
    assert _shipped([form], RUNNING_FWD) == _shipped([REV_FORMS[0]], RUNNING_FWD)


def test_an_angle_form_is_the_same_action_and_matches_the_same_patterns() -> None:
    cd = compiled("motor_drive", SHIPPED)
    linked = LinkedDevice(cd)
    acts = [normalize_one(linked, s["action"], s["target"], s["value"], s.get("unit"), None,
                          None, ()) for s in REV_FORMS]
    assert len(set(acts[1:])) == 1
    bits = {match_bits(cd.patterns, a, cd.symbols, cd.units) for a in acts}
    assert len(bits) == 1 and bits.pop() != 0


def test_an_angle_between_detents_counts_as_no_position() -> None:
    steps = [step("rotate", "DIRECTION", 20, unit="deg"),
             step("verify", condition="direction == FWD")]
    opt, ref = _shipped(steps, {"power": "ON", **FACTS})
    assert opt == ref == {("parameter", "detent:DIRECTION", 1)}
    r = run("motor_drive", steps, {"power": "ON"}, folder=SHIPPED)
    assert r.rollout.stopped == 1 and not r.accepted
    assert "counts as no position" in r.findings[0].message


TOY = """device toy {
  manual m "toy.md"
  state a: enum {OFF, ON} = OFF
  state lock: bool = true
  control SW: switch {OFF, ON} {
    rotation 0 .. 90 deg
    positions OFF at 0, ON at 90 deg tolerance 5 @m:1 "line one"
    bind a
  } @m:1
  control SEL: selector {LOW, HIGH} { rotation 0 .. 90 deg } @m:2
  safety locked: when lock forbid rotate(SW, 88 deg) @m:3
}
"""


def test_a_pattern_angle_means_its_position_and_detents_have_a_tolerance(
        tmp_path: Path) -> None:
    cd = compile_text(tmp_path, TOY)
    for form in (step("toggle", "SW", "ON"), step("rotate", "SW", 86, unit="deg")):
        assert rules_at(run_compiled(cd, [form])) == {("safety", "locked", 1)}
    assert rules_at(run_compiled(cd, [step("rotate", "SW", 84)])) == {
        ("parameter", "detent:SW", 1)}
    assert run_compiled(cd, [step("rotate", "SW", 3), step("verify", condition="a == OFF")],
                        {"lock": False}).accepted


def test_a_number_on_a_positional_control_without_angles_is_exit_2(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cd = compile_text(tmp_path, TOY)
    with pytest.raises(InputError) as e:
        normalize_one(LinkedDevice(cd), "rotate", "SEL", 45, "deg", None, None, ("steps", 0))
    (issue,) = e.value.issues
    assert issue.code == "E105" and "no angles for SEL" in issue.message
    assert issue.help is not None and "rotate(SEL, NAME)" in issue.help
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"device": "toy", "steps": [
        {"action": "rotate", "target": "SEL", "value": 45}]}))
    assert main(["check", str(plan), "--specs", str(tmp_path / "toy.maco"), "--no-cache"]) == 2
    assert "E105" in capsys.readouterr().err


def test_the_twist_of_an_estop_is_still_an_angle() -> None:
    r = run("generator", [step("press", "ESTOP"), step("rotate", "ESTOP", 45, unit="deg")],
            folder=SHIPPED)
    assert not any(f.rule.startswith(("detent:", "rotation:")) for f in r.findings)


@pytest.mark.parametrize(("attr", "code", "words"), [
    ("positions OFF at 0 deg", "E019", "leave out ON"),
    ("positions OFF at 0, ON at 90, UP at 45 deg", "E012", "'UP' is not a position"),
    ("positions OFF at 0, ON at 120 deg", "E019", "outside the rotation range"),
    ("positions OFF at 0, ON at 8 deg tolerance 5", "E019", "overlap"),
    ("positions OFF at 0, ON at 90 mm", "E014", "expected a unit like deg"),
])
def test_lint_checks_the_angles(tmp_path: Path, attr: str, code: str, words: str) -> None:
    f = tmp_path / "toy.maco"
    f.write_text(TOY.replace('positions OFF at 0, ON at 90 deg tolerance 5', attr))
    (tmp_path / "toy.md").write_text("line one\nline two\nline three\n")
    diags = [d for d in static_checks(load_spec([f])).diagnostics if d.severity == "error"]
    assert [(d.code, words in d.message) for d in diags] == [(code, True)], diags


def test_the_shipped_positional_controls_give_their_angles() -> None:
    for name in ("engine", "generator", "laser", "motor_drive"):
        for c in ir(name, SHIPPED).controls:
            if c.positions and c.kind in ("selector", "switch", "keyswitch"):
                assert c.angles is not None, f"{name}.{c.name}"
                assert c.angles.provenance is not None and c.angles.provenance.quote


@pytest.mark.parametrize(("angle", "fault"), [
    (45.0000000001, None), (44.9999999999, None), (1e-10, None),
    (45.00001, "rotation:DIRECTION"), (0.00001, "detent:DIRECTION"),
])
def test_both_verifiers_read_a_detent_edge_alike(angle: float, fault: str | None) -> None:
    """A rounding-sized offset still lands on its detent, a measurable one does not."""
    steps = [step("rotate", "DIRECTION", angle, unit="deg")]
    opt, ref = _shipped(steps, {"power": "ON", **FACTS,
                                "direction": "OFF", "dir_off_s": 5})
    assert opt == ref
    assert {r for kind, r, _ in opt if kind == "parameter"} == ({fault} if fault else set())
