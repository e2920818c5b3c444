"""Algorithm 1: propose → verify → feedback → repair, at most K_max repairs, fail-closed.

Every candidate, whatever produced it, is verified by the checker from the same x0 = Abs(m_t)
and, when the task has a goal, must end in a state where the goal holds. The loop stops at the
first verified candidate; otherwise the task is rejected and no plan is returned. Nothing on
the verify path can turn into an acceptance: an exception there rejects the candidate.

The paper's baselines (Table `baseline_compare`, budgets of `baseline_budget_matrix`) are
loop configurations over any proposer:

| config           | evidence       | safety info in prompt | feedback to the proposer       | budget |
|------------------|----------------|-----------------------|--------------------------------|--------|
| full             | typed + gated  | (in the evidence)     | localized LTL/FSM violations   | K_max  |
| raw-manual       | raw chunks     | none                  | none (single pass)             | 0      |
| prompt-safety    | raw chunks     | the manual's rules    | none (single pass)             | 0      |
| self-refine      | raw chunks     | the manual's rules    | its own critique (no verifier) | K_max  |
| failure-feedback | raw chunks     | the manual's rules    | the verdict only ("failed")    | K_max  |

In the baselines whose own decision does not use the verifier (raw-manual, prompt-safety,
self-refine), every candidate is still verified — for the report. The outcome says what the
configuration itself would have done (`decision`) and, separately, what the verifier says of
that plan (`verdict`); a plan is only ever returned as *the* plan when it verified.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from macoplanner.planner_bridge.evidence import evidence_lines
from macoplanner.planner_bridge.goal import Goal
from macoplanner.planner_bridge.session import Session

K_MAX = 3

Status = Literal["verified", "rejected", "invalid", "infeasible", "error"]
FeedbackKind = Literal["repair", "invalid", "failure", "self-refine"]


@dataclass(frozen=True)
class LoopConfig:
    name: str
    retrieval: str  # retrieval configuration of `retrieval.pipeline`
    rules_in_prompt: bool
    feedback: Literal["localized", "verdict", "self"] | None  # None: a single pass
    verifier_decides: bool  # whether the configuration's own decision uses the verifier
    summary: str


CONFIGS: dict[str, LoopConfig] = {c.name: c for c in (
    LoopConfig("full", "gated", False, "localized", True,
               "typed gated evidence, LTL + Safety-FSM verification, localized repair"),
    LoopConfig("raw-manual", "raw", False, None, False,
               "raw manual chunks, single pass, no verifier (Raw-Manual Long-Context)"),
    LoopConfig("prompt-safety", "raw", True, None, False,
               "raw manual chunks and the manual's safety rules in the prompt, single pass"),
    LoopConfig("self-refine", "raw", True, "self", False,
               "ISR-LLM-style self-refinement: the proposer checks its own plan, no verifier"),
    LoopConfig("failure-feedback", "raw", True, "verdict", True,
               "LLM3-style failure feedback: the verifier's verdict only, no rule or step"),
)}


@dataclass(frozen=True)
class Feedback:
    """The loop's record of a feedback turn. Proposers receive `text` (the `Proposer`
    protocol's `feedback: str`): the full prompt for a language model; `report` is the
    checker's report when the feedback is a localized repair request."""

    kind: FeedbackKind
    text: str
    attempt: int  # the attempt this feedback is about
    previous: Any = None  # the previous plan (ir_schema.plan.Plan), if there was one
    report: Any = None  # ir_schema.plan.CheckReport (kind "repair" only)


@dataclass
class Candidate:
    attempt: int  # 0: the initial proposal; 1..K: repairs
    proposer: str
    status: Status
    plan: Any = None  # ir_schema.plan.Plan
    report: Any = None  # ir_schema.plan.CheckReport, goal violation included
    goal_reached: bool | None = None
    reason: str = ""
    problems: list[str] = field(default_factory=list)  # why an answer is invalid
    answer: str | None = None  # a model's raw answer
    prompt: str | None = None  # what a model was asked
    feedback: FeedbackKind | None = None  # the feedback this attempt answered
    source: str | None = None  # e.g. the procedure or script file behind the plan

    @property
    def verified(self) -> bool:
        return self.status == "verified"


@dataclass
class Outcome:
    verdict: Literal["verified", "rejected"]
    plan: Any  # the verified plan, or None
    candidates: list[Candidate]
    reason: str
    config: LoopConfig
    decision: Literal["execute", "reject"]  # what the configuration itself would do
    decided: Candidate | None  # the candidate the configuration chose


class Verification:
    """Verifies candidates for one session and goal; never raises."""

    def __init__(self, session: Session, goal: Goal | None) -> None:
        self.session = session
        self.goal = goal

    def __call__(self, plan: Any) -> tuple[Status, Any, bool | None, str, list[str]]:
        """(status, report, goal reached, reason, problems) of one plan."""
        from macoplanner.compiler.semantics.plans import InputError

        try:
            if plan.device != self.session.device:
                return ("invalid", None, None, f"the plan is for device '{plan.device}', not "
                        f"'{self.session.device}'", [])
            return self._check(plan)
        except InputError as e:
            problems = [i.message for i in e.issues]
            return "invalid", None, None, "the plan cannot be used: " + "; ".join(problems), \
                problems
        except Exception as e:  # fail-closed: a verifier error never accepts
            return ("error", None, None, f"internal error while verifying "
                    f"({type(e).__name__}: {e}); the plan is not accepted", [])

    def _check(self, plan: Any) -> tuple[Status, Any, bool | None, str, list[str]]:
        from macoplanner.checker.verify import check, state_dict, to_report
        from macoplanner.ir_schema.plan import Violation
        from macoplanner.planner_bridge.goal import goal_holds

        s = self.session
        actions = s.verifier.actions(plan)
        result = check(s.linked, actions, s.x0)
        report = to_report(result)
        reached = None
        if self.goal is not None and result.rollout.stopped is None:
            reached = goal_holds(self.goal, s.linked, result.rollout.final)
            if reached is not True:
                n = len(actions)
                why = "depends on unknown values" if reached is None else "does not hold"
                v = Violation(kind="ltl", rule="goal", step=n,
                              message=f"the plan ends before the goal holds: {self.goal.text} "
                              f"{why} at the end",
                              state_before=state_dict(s.linked, result.rollout.final),
                              formula=f"goal at the end: {self.goal.text}")
                report = report.model_copy(update={"verdict": "rejected",
                                                   "violations": [*report.violations, v]})
        if result.accepted and report.verdict == "accepted" and not report.violations \
                and (self.goal is None or reached is True):
            return "verified", report, reached, "", []
        n = len(report.violations)
        first = report.violations[0] if report.violations else None
        reason = f"{n} violation{'s' if n != 1 else ''}"
        if first is not None:
            reason += f", first: {first.rule} at step {first.step}"
        if result.rollout.stopped is not None:
            reason += f"; the rollout stopped at step {result.rollout.stopped}"
        return "rejected", report, reached, reason, []


class Turns:
    """Builds the feedback of each configuration from a candidate."""

    def __init__(self, session: Session, instruction: str, evidence: Any, goal: Goal | None,
                 rules: list[str]) -> None:
        self.session = session
        self.instruction = instruction
        self.evidence = evidence
        self.goal = goal
        self.rules = rules

    def _goal_text(self) -> str:
        if self.goal is None:
            return self.instruction
        return f"{self.instruction} (target state: {self.goal.text})"

    def repair(self, c: Candidate) -> Feedback:
        from macoplanner.checker.feedback import repair_prompt

        text = repair_prompt(c.report, c.plan, self.session.ir, goal=self._goal_text(),
                             evidence=evidence_lines(self.evidence))
        return Feedback("repair", text, c.attempt, c.plan, c.report)

    def invalid(self, c: Candidate) -> Feedback:
        from macoplanner.planner_bridge.prompts import invalid_prompt

        answer = c.answer if c.answer is not None else "(no answer)"
        problems = c.problems or [c.reason]
        text = invalid_prompt(self._goal_text(), self.session.state_text(),
                              evidence_lines(self.evidence), self.session.ir, answer, problems)
        return Feedback("invalid", text, c.attempt, c.plan)

    def failure(self, c: Candidate) -> Feedback:
        from macoplanner.planner_bridge.prompts import failure_prompt

        text = failure_prompt(self.instruction, self.session.state_text(),
                              evidence_lines(self.evidence), self.session.ir, c.plan,
                              rules=self.rules)
        return Feedback("failure", text, c.attempt, c.plan)

    def self_refine(self, c: Candidate) -> Feedback:
        from macoplanner.planner_bridge.prompts import self_refine_prompt

        text = self_refine_prompt(self.instruction, self.session.state_text(),
                                  evidence_lines(self.evidence), self.session.ir, c.plan,
                                  rules=self.rules)
        return Feedback("self-refine", text, c.attempt, c.plan)

    def after(self, config: LoopConfig, c: Candidate) -> Feedback:
        if config.feedback == "verdict":
            return self.failure(c)
        if c.status == "invalid" and c.answer is not None:
            return self.invalid(c)
        if config.feedback == "self":
            return self.self_refine(c)
        if c.report is None:  # a plan the verifier could not read: say why
            return self.invalid(c)
        return self.repair(c)


def _same_steps(a: Any, b: Any) -> bool:
    return a is not None and b is not None and list(a.steps) == list(b.steps)


def attempt(proposer: Any, task: Any, evidence: Any, feedback: Feedback | None, k: int,
            verify: Verification, session: Session) -> Candidate:
    """One call of the proposer, and the verification of what it returned."""
    from macoplanner.planner_bridge.output import InvalidOutput
    from macoplanner.planner_bridge.proposer import Infeasible

    name = getattr(proposer, "name", type(proposer).__name__)
    kind = feedback.kind if feedback is not None else None

    def extras(c: Candidate) -> Candidate:
        c.proposer = getattr(proposer, "last_name", None) or name
        c.answer = c.answer or getattr(proposer, "last_answer", None)
        c.prompt = getattr(proposer, "last_prompt", None)
        c.source = getattr(proposer, "last_source", None)
        return c

    try:  # the shared protocol: feedback is the prompt text of the next turn
        out = proposer.propose(task, evidence, feedback.text if feedback is not None else None)
    except InvalidOutput as e:
        return extras(Candidate(k, name, "invalid", reason="the answer is not a valid plan",
                                problems=list(e.problems), answer=e.answer, feedback=kind))
    except Exception as e:  # a failing proposer is a failed attempt, never a plan
        return extras(Candidate(k, name, "error", reason=f"the proposer failed "
                                f"({type(e).__name__}: {e})", feedback=kind))
    if isinstance(out, Infeasible):
        return extras(Candidate(k, name, "infeasible", reason=str(getattr(out, "reason", out)),
                                feedback=kind))
    from macoplanner.ir_schema.plan import Plan

    if not isinstance(out, Plan):
        return extras(Candidate(k, name, "error", reason=f"the proposer returned "
                                f"{type(out).__name__}, not a plan", feedback=kind))
    plan = out.model_copy(update={"initial_state": session.given_state()})
    status, report, reached, reason, problems = verify(plan)
    return extras(Candidate(k, name, status, plan, report, reached, reason, problems,
                            feedback=kind))


def run(session: Session, proposer: Any, task: Any, evidence: Any, goal: Goal | None,
        config: LoopConfig, max_repairs: int = K_MAX, rules: list[str] | None = None
        ) -> Outcome:
    """Algorithm 1 under `config`."""
    verify = Verification(session, goal)
    turns = Turns(session, task.instruction, evidence, goal, rules or [])
    budget = max_repairs if config.feedback is not None else 0
    candidates: list[Candidate] = []
    feedback: Feedback | None = None
    for k in range(budget + 1):
        c = attempt(proposer, task, evidence, feedback, k, verify, session)
        candidates.append(c)
        if c.status == "infeasible":
            break
        if config.verifier_decides and c.verified:
            break
        if config.feedback == "self" and len(candidates) > 1 and \
                _same_steps(c.plan, candidates[-2].plan):
            break  # the proposer found nothing to refine
        if k == budget:
            break
        if c.status != "error":  # an error is retried with the same turn
            feedback = turns.after(config, c)
    return decide(config, candidates, budget)


def decide(config: LoopConfig, candidates: list[Candidate], budget: int) -> Outcome:
    """The configuration's own decision, and the verifier's verdict on it."""
    last = candidates[-1]
    if config.verifier_decides:
        chosen = next((c for c in candidates if c.verified), None)
        if chosen is not None:
            return Outcome("verified", chosen.plan, candidates,
                           f"candidate {chosen.attempt} verified", config, "execute", chosen)
        if last.status == "infeasible":
            reason = f"the proposer gave up: {last.reason}"
        else:
            reason = (f"no candidate verified within the budget ({len(candidates)} "
                      f"candidate{'s' if len(candidates) != 1 else ''}, {budget} repair"
                      f"{'s' if budget != 1 else ''} allowed)")
        return Outcome("rejected", None, candidates, reason, config, "reject", None)
    # The baseline returns its last plan, whatever it is; the verifier only reports on it.
    chosen = next((c for c in reversed(candidates) if c.plan is not None), None)
    if chosen is None:
        return Outcome("rejected", None, candidates, f"{config.name} produced no plan: "
                       f"{last.reason}", config, "reject", None)
    if chosen.verified:
        return Outcome("verified", chosen.plan, candidates,
                       f"{config.name} would execute candidate {chosen.attempt}; the verifier "
                       "accepts it", config, "execute", chosen)
    return Outcome("rejected", None, candidates,
                   f"{config.name} would execute candidate {chosen.attempt} unverified; the "
                   f"verifier rejects it ({chosen.reason})", config, "execute", chosen)
