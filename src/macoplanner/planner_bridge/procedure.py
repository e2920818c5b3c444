"""The `procedure` proposer: the manual's own procedure, instantiated for the current state.

Instantiation is the checker's (`checker.procedures.instantiate`, the same code `macoplanner
test` runs for `run PROC`): the steps whose `when` holds in the predicted state, guards
taking their branches. A procedure *fits* when its precondition holds in x0, its
instantiation meets every `pre`/`post` of the procedure on the predicted states, and — when
the task has a goal — the goal holds in the state the instantiation ends in. Candidates
are tried in order — the procedure matching the instruction first, then the procedures among
the gated evidence — one per attempt: feedback on a rejected plan moves on to the next
candidate, since a manual procedure cannot be edited. When none fits, the answer is
`Infeasible` with the reason for each candidate (the default proposer then asks Fast
Downward).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from macoplanner.ir_schema.plan import Plan
from macoplanner.planner_bridge.proposer import Infeasible, ProposalTask
from macoplanner.planner_bridge.session import Session

if TYPE_CHECKING:
    from macoplanner.planner_bridge.registry import ProposerContext


def action_step(action: Any, symbols: Any) -> dict[str, Any]:
    """A normalized checker `Action` → a plan.json step."""
    from macoplanner.compiler.semantics.values import json_value

    p = action.primitive
    if p == "verify":
        return {"action": "verify", "condition": action.condition}
    if p == "wait":
        return {"action": "wait", "seconds": float(action.seconds or 0.0)}
    step: dict[str, Any] = {"action": p, "target": action.target}
    if p in ("toggle", "rotate") and action.value is not None:
        if isinstance(action.value, float):
            c = symbols.controls.get(action.target)
            step["value"] = json_value(action.value)
            unit = c.value_unit(symbols.slots) if c is not None else None
            if unit:
                step["unit"] = unit
        else:
            step["value"] = action.value
    return step


def instantiate_plan(session: Session, name: str, goal: Any = None
                     ) -> tuple[Any | None, str | None]:
    """(plan, None) if procedure `name` fits the session's state (and reaches `goal`, a
    `goal.Goal`), else (None, why)."""
    from macoplanner.compiler.semantics.plans import InputError
    from macoplanner.compiler.semantics.procedures import instantiate
    from macoplanner.compiler.semantics.rollout import SpecModelError
    from macoplanner.ir_schema import expr as X
    from macoplanner.ir_schema.plan import Plan
    from macoplanner.planner_bridge.retrieval.state_holds import checker_holds

    proc = next((p for p in session.ir.procedures if p.name == name), None)
    if proc is None:
        return None, f"{name}: no such procedure"
    if proc.pre is not None:
        v = checker_holds(session.linked, list(session.x0.values))(proc.pre)
        if v is not True:
            what = "does not hold" if v is False else "depends on unknown values"
            return None, f"{name}: its precondition {X.to_text(proc.pre)} {what}"
    try:
        inst = instantiate(session.linked, session.ir, name, list(session.x0.values))
    except (InputError, SpecModelError, KeyError) as e:
        return None, f"{name}: cannot be instantiated ({e})"
    if inst.ended_by or inst.problems:
        return None, f"{name}: " + "; ".join(dict.fromkeys(
            [*([inst.ended_by] if inst.ended_by else []), *inst.problems]))
    if goal is not None:
        from macoplanner.checker.verify import check
        from macoplanner.planner_bridge.goal import goal_holds

        r = check(session.linked, inst.actions, session.x0).rollout
        if r.stopped is not None or goal_holds(goal, session.linked, r.final) is not True:
            return None, f"{name}: does not reach the goal {goal.text}"
    sym = session.linked.cd.symbols
    steps = [action_step(a, sym) for a in inst.actions]
    return Plan(device=session.device, initial_state=session.given_state(), steps=steps), None


class ProcedureProposer:
    """Proposes manual procedures, best match first, one per attempt."""

    name = "procedure"

    def __init__(self, session: Session, preferred: Sequence[str] = (), goal: Any = None
                 ) -> None:
        self.session = session
        self.preferred = list(preferred)
        self.goal = goal
        self.tried: list[str] = []
        self.skipped: list[str] = []  # why each non-fitting candidate was passed over
        self.last_source: str | None = None  # the procedure behind the last plan

    def candidates(self, evidence: list[Any]) -> list[str]:
        from_evidence = [r.evidence.id for r in evidence
                         if getattr(getattr(r, "evidence", None), "type", None) == "proc"]
        return list(dict.fromkeys([*self.preferred, *from_evidence]))

    def propose(self, task: ProposalTask, evidence: list[Any], feedback: str | None
                ) -> Plan | Infeasible:
        self.last_source = None
        for name in self.candidates(evidence):
            if name in self.tried:
                continue
            self.tried.append(name)
            plan, why = instantiate_plan(self.session, name, self.goal)
            if plan is not None:
                self.last_source = name
                return plan
            self.skipped.append(why or name)
        reasons = "; ".join(self.skipped) or "the device has no procedures"
        return Infeasible(f"no manual procedure fits the current state ({reasons})")


class PrerequisiteProposer:
    """The matching procedure behind a planned prefix: when the procedure's precondition
    does not hold, a planner (Fast Downward) is asked for a plan that reaches it, and the
    procedure is instantiated from the state that prefix ends in. One proposal per task."""

    name = "procedure+prefix"

    def __init__(self, session: Session, procedure: str | None, planner: Any,
                 goal: Any = None) -> None:
        self.session = session
        self.procedure = procedure
        self.planner = planner
        self.goal = goal
        self.done = False
        self.last_source: str | None = None

    def propose(self, task: ProposalTask, evidence: list[Any], feedback: str | None
                ) -> Plan | Infeasible:
        from macoplanner.checker.verify import check
        from macoplanner.compiler.semantics.procedures import instantiate
        from macoplanner.ir_schema import expr as X
        from macoplanner.planner_bridge.goal import goal_holds

        self.last_source = None
        proc = next((p for p in self.session.ir.procedures if p.name == self.procedure), None)
        if self.done or proc is None or proc.pre is None:
            return Infeasible("no procedure whose precondition could be planned for")
        self.done = True
        pre = X.to_text(proc.pre)
        sub = ProposalTask(device=task.device, instruction=f"reach the precondition of "
                           f"{proc.name}", initial_state=dict(task.initial_state), goal=pre)
        prefix = self.planner.propose(sub, evidence, None)
        if isinstance(prefix, Infeasible):
            return Infeasible(f"{proc.name}: its precondition {pre} cannot be reached "
                              f"({prefix.reason})")
        s = self.session
        actions = s.verifier.actions(prefix)
        r = check(s.linked, actions, s.x0).rollout
        if r.stopped is not None:
            return Infeasible(f"{proc.name}: the plan to its precondition cannot be rolled out")
        inst = instantiate(s.linked, s.ir, proc.name, list(r.final))
        if inst.ended_by or inst.problems:
            why = "; ".join([*([inst.ended_by] if inst.ended_by else []), *inst.problems])
            return Infeasible(f"{proc.name} after the planned prefix: {why}")
        full = [*actions, *inst.actions]
        if self.goal is not None:
            end = check(s.linked, full, s.x0).rollout
            if end.stopped is not None or goal_holds(self.goal, s.linked, end.final) is not True:
                return Infeasible(f"{proc.name} after the planned prefix does not reach the "
                                  f"goal {self.goal.text}")
        sym = s.linked.cd.symbols
        self.last_source = f"{len(actions)} planned steps, then {proc.name}"
        return Plan(device=s.device, initial_state=s.given_state(),
                    steps=[action_step(a, sym) for a in full])


def from_context(ctx: ProposerContext) -> ProcedureProposer:
    return ProcedureProposer(ctx.session, [ctx.matched] if ctx.matched else [], ctx.goal)
