"""All checks of one plan, merged into one verdict (the check report of docs/formats.md).

rollout (preconditions, safety clauses, verify steps, parameters) → Safety-FSM replay →
LTLf rules through their DFAs. A plan is accepted only if it was rolled out to its end and no
check found anything; the verdict is computed before anything is printed, and an exception
anywhere on this path propagates (the CLI turns it into exit 3), so no error can turn into an
acceptance.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from macoplanner.checker import temporal
from macoplanner.compiler.semantics import fsm
from macoplanner.compiler.semantics.abstraction import Abstract, abstract
from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.findings import Finding
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.compiler.semantics.rollout import Rollout, rollout
from macoplanner.compiler.semantics.values import UNKNOWN, json_value


@dataclass
class CheckResult:
    device: str
    findings: list[Finding]
    rollout: Rollout
    linked: LinkedDevice

    @property
    def accepted(self) -> bool:
        return not self.findings and self.rollout.stopped is None

    @property
    def verdict(self) -> str:
        return "accepted" if self.accepted else "rejected"


def check(linked: LinkedDevice, actions: list[Action], x0: Abstract | list[Any]) -> CheckResult:
    """Verify normalized actions from x0 (an `Abstract`, or a plain state list)."""
    values = x0.values if isinstance(x0, Abstract) else x0
    reasons = x0.reasons if isinstance(x0, Abstract) else {}
    view = linked.view(UNKNOWN in values)
    r = rollout(view, actions, values, reasons)
    fsm.replay(view, r, r.findings)
    temporal.check_rules(view, r, r.findings)
    return CheckResult(linked.cd.name, r.findings.sorted(), r, linked)


def state_dict(linked: LinkedDevice, s: list[Any]) -> dict[str, Any]:
    return {info.name: json_value(v) for info, v in zip(linked.cd.symbols.slots, s, strict=True)}


def to_report(result: CheckResult) -> Any:
    """The `ir_schema.plan.CheckReport` of a result."""
    from macoplanner.ir_schema.plan import CheckReport, Source, Violation

    vs = []
    for f in result.findings:
        src = None
        if f.source is not None:
            src = Source(file=f.source[0], lines=f.source[1], quote=f.source[2])
        vs.append(Violation(kind=f.kind, rule=f.rule, step=f.step, message=f.message,
                            state_before=state_dict(result.linked, f.state), formula=f.formula,
                            source=src))
    if result.accepted and vs:  # defensive: the verdict is derived, never asserted
        raise AssertionError("accepted with violations")
    return CheckReport(verdict=result.verdict, device=result.device, violations=vs)


class Verifier:
    """The verifier as a library (planner bridge, fuzzing): one device, many plans."""

    def __init__(self, compiled: CompiledDevice) -> None:
        self.compiled = compiled
        self.linked = LinkedDevice(compiled)

    @classmethod
    def from_specs(cls, specs: str | Path, device: str, *, use_cache: bool = True) -> Verifier:
        from macoplanner.compiler.semantics.cache import load_devices

        devices = load_devices(specs, only=device, use_cache=use_cache)
        return cls(devices[device])

    def actions(self, plan: Any) -> list[Action]:
        """A `Plan` (or its dict) → normalized actions; `InputError` if malformed."""
        from macoplanner.compiler.semantics import plans

        plan = _as_plan(plan)
        return plans.normalize(self.linked, plan.steps)

    def initial(self, plan: Any = None, state: Any = None, *, now: float | None = None
                ) -> Abstract:
        initial_state = _as_plan(plan).initial_state if plan is not None else None
        return abstract(self.compiled, initial_state, state, now=now)

    def check_plan(self, plan: Any, state: Mapping[str, Any] | Any = None, *,
                   now: float | None = None) -> Any:
        """Verify a plan; returns the `CheckReport`. `InputError` for malformed input."""
        return to_report(self.run(plan, state, now=now))

    def run(self, plan: Any, state: Any = None, *, now: float | None = None) -> CheckResult:
        from macoplanner.compiler.semantics.plans import InputError, Issue

        plan = _as_plan(plan)
        if plan.device != self.compiled.name:
            raise InputError([Issue("E102", f"the plan is for device '{plan.device}', not "
                                    f"'{self.compiled.name}'", ("device",))])
        return check(self.linked, self.actions(plan), self.initial(plan, state, now=now))


def _as_plan(plan: Any) -> Any:
    from macoplanner.ir_schema.plan import Plan

    if isinstance(plan, Plan):
        return plan
    from pydantic import ValidationError

    from macoplanner.compiler.semantics.plans import InputError, schema_issues

    try:
        return Plan.model_validate(plan)
    except ValidationError as e:
        raise InputError(schema_issues(e)) from None
