"""Running the tests written inside spec files, and rule coverage.

A test's plan is its `steps`, or `run PROC`: the procedure instantiated from the `given`
state (`procedures.instantiate`). The plan is verified from the given state (spec defaults
for the rest) and the verdict compared with `expect`:

* `expect accepted` passes when the plan is accepted and, for `run`, every `pre`/`post` of
  the procedure holds on the predicted states;
* `expect rejected { RULE at STEP ... }` passes when the plan is rejected and every listed
  (RULE, STEP) is among the reported violations. RULE is a rule, safety clause, FSM or
  parameter name, or a violation kind (`precondition`, `verify`, `parameter`, ...) that
  matches any violation of that kind — precondition ids (`precondition:press(X)`) are not
  names the test syntax can write. Violations reported beyond the listed ones are shown but
  do not fail the test.

Coverage per device: the rules (LTLf rules, safety clauses, FSMs) that some passing rejecting
test sees violated, over all of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from macoplanner.compiler.semantics.findings import Finding
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.patterns import Action

if TYPE_CHECKING:
    from macoplanner.ir_schema import model as M

KINDS = frozenset({"ltl", "safety", "fsm", "precondition", "parameter", "verify"})


@dataclass
class Outcome:
    device: str
    name: str
    expect: str
    verdict: str | None = None
    passed: bool = False
    error: str | None = None  # the test itself cannot run (unknown names, ...)
    missing: list[tuple[str, int]] = field(default_factory=list)
    extra: list[Finding] = field(default_factory=list)
    findings: list[Finding] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    actions: list[str] = field(default_factory=list)


@dataclass
class DeviceRun:
    device: str
    outcomes: list[Outcome]
    rules: list[str]
    covered: list[str]

    @property
    def coverage(self) -> float:
        return 100.0 * len(self.covered) / len(self.rules) if self.rules else 100.0


def matches(f: Finding, rule: str, step: int) -> bool:
    return f.step == step and (f.rule == rule or (rule in KINDS and f.kind == rule))


def run_test(linked: LinkedDevice, device: M.Device, test: M.SpecTest) -> Outcome:
    from macoplanner.checker.verify import check
    from macoplanner.compiler.semantics.abstraction import abstract, given_document
    from macoplanner.compiler.semantics.plans import InputError, normalize_call
    from macoplanner.compiler.semantics.procedures import instantiate
    from macoplanner.compiler.semantics.rollout import SpecModelError

    o = Outcome(device.name, test.name, test.expect)
    cd = linked.cd
    try:
        x0 = abstract(cd, given_document(test))
        if test.run is not None:
            if not any(p.name == test.run for p in device.procedures):
                o.error = f"run {test.run}: no such procedure"
                return o
            inst = instantiate(linked, device, test.run, list(x0.values))
            actions: list[Action] = inst.actions
            o.problems = inst.problems
        else:
            actions = [normalize_call(linked, c, ("steps", i)) for i, c in enumerate(test.steps)]
        result = check(linked, actions, x0)
    except InputError as e:
        o.error = "; ".join(i.message for i in e.issues)
        return o
    except SpecModelError as e:
        o.error = f"the action model cannot be executed: {e}"
        return o
    o.actions = [a.text(cd.symbols) for a in actions]
    o.verdict = result.verdict
    o.findings = result.findings
    if test.expect == "accepted":
        o.passed = result.accepted and not o.problems
        o.extra = list(result.findings)
        return o
    o.missing = [(e.rule, e.step) for e in test.expected
                 if not any(matches(f, e.rule, e.step) for f in result.findings)]
    o.extra = [f for f in result.findings
               if not any(matches(f, e.rule, e.step) for e in test.expected)]
    o.passed = not result.accepted and not o.missing
    return o


def run_device(linked: LinkedDevice, device: M.Device) -> DeviceRun:
    outcomes = [run_test(linked, device, t) for t in device.tests]
    rules = linked.cd.rule_names()
    seen = {f.rule for o in outcomes if o.passed and o.expect == "rejected" for f in o.findings}
    return DeviceRun(device.name, outcomes, rules, [r for r in rules if r in seen])
