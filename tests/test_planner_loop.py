"""Algorithm 1 and its baselines: bounded repair, fail-closed rejection, honest reports.

The proposers here are small scripted classes; the session, the verifier, the goal test and
the feedback prompts are the real ones (motor_drive spec). No language model is needed.
"""

from __future__ import annotations

import pytest

from macoplanner.ir_schema.plan import Plan
from macoplanner.planner_bridge import loop
from macoplanner.planner_bridge.evidence import EvidenceSet
from macoplanner.planner_bridge.goal import Goal, procedure_goal
from macoplanner.planner_bridge.proposer import Infeasible, ProposalTask
from macoplanner.planner_bridge.session import open_session

STATE = {"power": "ON", "guard_fitted": True, "enclosure_closed": True, "direction": "OFF"}
# START with READY dark (direction OFF): start_only_when_ready at step 2, and more.
BAD = [{"action": "move_to", "target": "START_BTN"}, {"action": "press", "target": "START_BTN"}]
GOOD = [{"action": "toggle", "target": "DIRECTION", "value": "FWD"},
        {"action": "verify", "condition": "LED_READY == ON"},
        {"action": "move_to", "target": "START_BTN"}, {"action": "press", "target": "START_BTN"}]


@pytest.fixture(scope="module")
def session():
    return open_session(["specs"], "motor_drive", dict(STATE))


def plan(steps, device="motor_drive"):
    return Plan(device=device, steps=steps)


class Script:
    """Returns its plans in turn (the last one forever) and records the feedback it got."""

    name = "script"

    def __init__(self, *answers):
        self.answers = list(answers)
        self.feedback = []

    def propose(self, task, evidence, feedback):
        self.feedback.append(feedback)
        a = self.answers[min(len(self.feedback) - 1, len(self.answers) - 1)]
        if isinstance(a, Exception):
            raise a
        return a


def run(session, proposer, config="full", goal=None, max_repairs=3):
    task = ProposalTask(device="motor_drive", instruction="start the motor",
                        initial_state=session.given_state())
    return loop.run(session, proposer, task, EvidenceSet([], "gated", "deterministic"), goal,
                    loop.CONFIGS[config], max_repairs)


def test_a_proposer_that_never_fixes_its_plan_is_rejected_after_exactly_three_repairs(session):
    p = Script(plan(BAD))
    out = run(session, p)
    assert out.verdict == "rejected" and out.plan is None and out.decision == "reject"
    assert [c.attempt for c in out.candidates] == [0, 1, 2, 3]
    assert all(c.status == "rejected" for c in out.candidates)
    assert p.feedback[0] is None and len(p.feedback) == 4
    for text in p.feedback[1:]:  # localized: the rule, the step, the pre-action state
        assert "start_only_when_ready at step 2" in text
        assert "pre-action state:" in text and "direction=OFF" in text
    assert "no candidate verified within the budget (4 candidates, 3 repairs" in out.reason


def test_the_loop_stops_at_the_first_verified_candidate(session):
    p = Script(plan(BAD), plan(GOOD), plan(BAD))
    out = run(session, p)
    assert out.verdict == "verified" and out.decision == "execute"
    assert [c.status for c in out.candidates] == ["rejected", "verified"]
    assert out.plan.steps == plan(GOOD).steps
    assert out.plan.initial_state == session.given_state()  # the state it was verified from
    assert len(p.feedback) == 2


def test_the_repair_budget_is_configurable(session):
    assert len(run(session, Script(plan(BAD)), max_repairs=0).candidates) == 1
    assert len(run(session, Script(plan(BAD)), max_repairs=5).candidates) == 6


def test_an_exception_in_the_verifier_rejects_the_candidate(session, monkeypatch):
    import macoplanner.checker.verify as V

    def broken(*a, **kw):
        raise RuntimeError("the DFA table is corrupt")

    monkeypatch.setattr(V, "check", broken)
    out = run(session, Script(plan(GOOD)))
    assert out.verdict == "rejected" and out.plan is None
    assert {c.status for c in out.candidates} == {"error"}
    assert "internal error while verifying" in out.candidates[0].reason


def test_a_failing_proposer_is_a_failed_attempt_never_a_plan(session):
    p = Script(ConnectionError("endpoint down"), plan(GOOD))
    out = run(session, p)
    assert [c.status for c in out.candidates] == ["error", "verified"]
    assert p.feedback == [None, None]  # an error is retried with the same turn
    weird = Script({"steps": GOOD})  # not a Plan at all
    assert run(session, weird, max_repairs=0).candidates[0].status == "error"


def test_infeasible_ends_the_loop_with_a_rejection(session):
    out = run(session, Script(plan(BAD), Infeasible("the interlock is open")))
    assert [c.status for c in out.candidates] == ["rejected", "infeasible"]
    assert out.verdict == "rejected" and "the interlock is open" in out.reason


def test_unusable_plans_are_invalid_candidates(session):
    out = run(session, Script(plan(GOOD, device="generator"),
                              plan([{"action": "press", "target": "NO_SUCH_BUTTON"}]),
                              plan(GOOD)))
    assert [c.status for c in out.candidates] == ["invalid", "invalid", "verified"]
    assert "unknown control 'NO_SUCH_BUTTON'" in out.candidates[1].reason


def test_a_legal_plan_that_misses_the_goal_is_not_verified(session):
    goal = procedure_goal(session.ir, "MD_06")  # post: running
    idle = plan([{"action": "verify", "condition": "LED_FAULT == OFF"}])
    p = Script(idle)
    out = run(session, p, goal=goal, max_repairs=1)
    assert out.verdict == "rejected"
    v = out.candidates[0].report.violations[-1]
    assert (v.kind, v.rule, v.step) == ("ltl", "goal", 1)
    assert "append the missing steps" in p.feedback[1]
    assert run(session, Script(plan(GOOD)), goal=goal).verdict == "verified"


def test_unknown_state_values_fail_closed(session):
    stale = {"format": "device-memory",
             "control_states": {"power": "ON", "guard_fitted": True, "enclosure_closed": True,
                                "direction": "FWD"}, "timestamp": 0.0,
             "now": 10.0}  # every reading is 10 s old: unknown
    s = open_session(["specs"], "motor_drive", stale)
    out = run(s, Script(plan(GOOD[2:])), max_repairs=0)
    assert out.verdict == "rejected"
    assert "unknown" in " ".join(v.message for v in out.candidates[0].report.violations)


def test_raw_manual_reports_what_it_would_execute_and_what_the_verifier_says(session):
    p = Script(plan(BAD), plan(GOOD))
    out = run(session, p, config="raw-manual")
    assert len(out.candidates) == 1 and p.feedback == [None]  # single pass, no verifier loop
    assert out.decision == "execute" and out.decided is out.candidates[0]
    assert out.verdict == "rejected" and out.plan is None  # never handed out as the plan
    assert out.candidates[0].report.violations  # verified for the report
    assert "would execute candidate 0 unverified" in out.reason
    ok = run(session, Script(plan(GOOD)), config="prompt-safety")
    assert ok.verdict == "verified" and ok.decision == "execute"


def test_self_refine_gets_no_verifier_feedback_and_returns_its_last_plan(session):
    p = Script(plan(BAD), plan(BAD[1:]), plan(BAD[1:]))
    out = run(session, p, config="self-refine")
    assert len(out.candidates) == 3  # stops once the proposer no longer changes its plan
    for text in p.feedback[1:]:
        assert "start_only_when_ready" not in text and "step 2" not in text
        assert "Candidate plan:" in text
    assert out.decided is out.candidates[-1] and out.verdict == "rejected"
    assert out.plan is None and out.decision == "execute"


def test_failure_feedback_gives_the_verdict_only(session):
    p = Script(plan(BAD), plan(BAD), plan(GOOD))
    out = run(session, p, config="failure-feedback")
    assert [c.status for c in out.candidates] == ["rejected", "rejected", "verified"]
    for text in p.feedback[1:]:
        assert "failed" in text and "start_only_when_ready" not in text
        assert "pre-action state" not in text
    assert out.verdict == "verified"


def test_goal_conditions_resolve_against_the_device(session):
    from macoplanner.planner_bridge.goal import GoalError, check_goal, condition_of

    check_goal(Goal(condition_of({"running": True, "source": "VFD"}), "test"), session.linked)
    assert Goal(condition_of({"speed_hz": 30.0}), "t").text == "speed_hz == 30"
    with pytest.raises(GoalError, match="unknown name 'warp'"):
        check_goal(Goal(condition_of("warp == ON"), "test"), session.linked)
    with pytest.raises(GoalError, match="does not parse"):
        condition_of("running ==")
