"""Rule templates mean what they say (docs/spec-language.md, "Rule templates"): each one's
exact LTLf, read "every time" by default, with the first-occurrence reading named apart; the
optimized and the reference verifier agree on the plans each rejects."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

from checker_support import ROOT, compile_text, run_compiled
from macoplanner.checker.fuzz_check import Checks
from macoplanner.grammar.loader import load_spec

DOC = ROOT / "docs" / "spec-language.md"

TOY = """device toy {
  manual m "toy.md"
  state c: bool = false
  state hazard: bool = false
  control P: button
  control C: button
  control D: button
  control K: button
  action press(C) {
    set c = true
  }
  action press(D) {
    set c = false
  }
  action press(P) {
    set c = false
  }
  action press(K) {
    set hazard = false
  }
  RULES
}
"""


def _doc_rules() -> list[tuple[str, str]]:
    """(rule line, formula in its comment) of the code block of "Temporal rules"."""
    text = DOC.read_text(encoding="utf-8")
    section = text[text.index("## Temporal rules"):text.index("## Tests")]
    block = section.split("```")[1]
    out = []
    for line in block.splitlines():
        if ":" in line.split("=")[0] and "#" in line:
            rule, formula = line.split("#", 1)
            out.append((rule.strip(), formula.strip()))
    return out


def test_every_template_is_documented_with_its_exact_formula(tmp_path: Path) -> None:
    rules = _doc_rules()
    f = tmp_path / "doc.maco"
    f.write_text("device doc {\n" + "\n".join(r for r, _ in rules) + "\n}\n", encoding="utf-8")
    res = load_spec([str(f)])
    assert res.ok, [str(d) for d in res.diagnostics]
    device = res.spec.devices[0]
    assert {r.template for r in device.rules} == {
        "invariant", "forbid", "precedence", "precedence_first", "response",
        "response_within", "next", "absence"}
    for r, (_, formula) in zip(device.rules, rules, strict=True):
        assert str(r.formula) == formula, r.name


def test_every_template_has_a_rejected_plan_in_the_docs() -> None:
    text = DOC.read_text(encoding="utf-8")
    section = text[text.index("**Rule templates**"):text.index("**Timers**")]
    items = re.findall(r"^- `([^`]+)`", section, flags=re.M)
    assert len(items) == 8
    for item in re.split(r"^- ", section, flags=re.M)[1:]:
        assert "Rejects" in item or "Rejected" in item, item[:40]


def _device(tmp: Path, rules: str) -> Any:
    cd = compile_text(tmp, TOY.replace("RULES", rules))
    d = load_spec([str(tmp / "toy.maco")]).spec.device("toy")
    return cd, Checks(d, cd)


def _press(*names: str) -> list[dict[str, Any]]:
    return [{"action": "press", "target": n} for n in names]


def _verdict(tmp: Path, rules: str, steps: list[dict[str, Any]],
             initial: dict[str, Any] | None = None) -> set[tuple[str, int]]:
    """The rule violations found, checked against the reference verifier."""
    cd, checks = _device(tmp, rules)
    plan = {"device": "toy", "initial_state": initial or {}, "steps": steps}
    failure, _, _ = checks.differential(plan)
    assert failure is None, failure.message
    return {(f.rule, f.step) for f in run_compiled(cd, steps, initial).findings}


PRECEDENCE = 'rule r: require c before press(P) @m:1 "line one"'
FIRST = 'rule r: require c before first press(P) @m:1 "line one"'


def test_precedence_holds_every_time(tmp_path: Path) -> None:
    # P uses c up: the c before the first P does not serve the second one
    assert _verdict(tmp_path, PRECEDENCE, _press("C", "P", "P")) == {("r", 3)}
    assert _verdict(tmp_path, PRECEDENCE, _press("C", "P", "D", "P")) == {("r", 4)}
    assert _verdict(tmp_path, PRECEDENCE, _press("C", "P", "C", "P")) == set()
    assert _verdict(tmp_path, PRECEDENCE, _press("P")) == {("r", 1)}


def test_precedence_consumed_by_the_previous_p(tmp_path: Path) -> None:
    """An action prerequisite is used up by the p it precedes."""
    rules = 'rule r: require press(C) before press(P) @m:1 "line one"'
    assert _verdict(tmp_path, rules, _press("C", "P", "P")) == {("r", 3)}
    assert _verdict(tmp_path, rules, _press("C", "P", "C", "P")) == set()


def test_precedence_before_first_governs_only_the_first(tmp_path: Path) -> None:
    assert _verdict(tmp_path, FIRST, _press("C", "P", "P")) == set()
    assert _verdict(tmp_path, FIRST, _press("P")) == {("r", 1)}


NEXT_STATE = 'rule r: after hazard next press(K) @m:1 "line one"'
NEXT_ACTION = 'rule r: after press(C) next press(K) @m:1 "line one"'


def test_next_after_a_state_is_the_step_taken_in_it(tmp_path: Path) -> None:
    hazard = {"hazard": True}
    assert _verdict(tmp_path, NEXT_STATE, _press("K"), hazard) == set()
    moved = [{"action": "move_to", "target": "K"}, *_press("K")]
    assert _verdict(tmp_path, NEXT_STATE, moved, hazard) == {("r", 1)}
    assert _verdict(tmp_path, NEXT_STATE, [], hazard) == {("r", 0)}


def test_next_after_an_action_is_the_following_step(tmp_path: Path) -> None:
    assert _verdict(tmp_path, NEXT_ACTION, _press("C", "K")) == set()
    waited = [*_press("C"), {"action": "wait", "seconds": 1}, *_press("K")]
    assert _verdict(tmp_path, NEXT_ACTION, waited) == {("r", 2)}
    assert _verdict(tmp_path, NEXT_ACTION, _press("C")) == {("r", 1)}


def test_next_reads_a_condition_in_the_state_after_the_step(tmp_path: Path) -> None:
    """`after c next hazard`: hazard must hold after the step taken once c holds; that it
    holds in the state c held in is not enough (that would be G(c -> hazard))."""
    rule = 'rule r: after c next hazard @m:1 "line one"'
    both = {"c": True, "hazard": True}
    assert _verdict(tmp_path, rule, [], both) == {("r", 0)}  # no step taken: unanswered
    assert _verdict(tmp_path, rule, _press("D"), both) == set()  # hazard holds after it
    assert _verdict(tmp_path, rule, _press("K"), both) == {("r", 1)}  # K clears it


@pytest.mark.parametrize("rule", [PRECEDENCE, FIRST, NEXT_ACTION,
                                  'rule r: after c within 0 s hazard @m:1 "line one"'])
def test_fmt_prints_each_template_as_written(tmp_path: Path, rule: str) -> None:
    from macoplanner.compiler.fmt.printer import format_spec

    f = tmp_path / "toy.maco"
    (tmp_path / "toy.md").write_text("line one\n", encoding="utf-8")
    f.write_text(TOY.replace("RULES", rule), encoding="utf-8")
    assert rule in format_spec(load_spec([str(f)]).spec)
