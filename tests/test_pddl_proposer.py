"""The proposer interface and the fast-downward proposer."""

from __future__ import annotations

from macoplanner.ir_schema.plan import Plan
from macoplanner.planner_bridge.fast_downward import FastDownwardProposer
from macoplanner.planner_bridge.proposer import Infeasible, ProposalTask, Proposer
from pddl_support import PANEL


def test_fast_downward_proposer_satisfies_the_protocol():
    p = FastDownwardProposer(str(PANEL))
    assert isinstance(p, Proposer)
    assert p.name == "fast-downward"


def test_proposes_a_plan_the_verifier_accepts():
    from macoplanner.checker.verify import Verifier

    p = FastDownwardProposer(str(PANEL))
    task = ProposalTask("panel", "get the lamp lit", {"power": "ON"}, {"lamp": True})
    plan = p.propose(task, [], None)
    assert isinstance(plan, Plan)
    assert [s.action for s in plan.steps] == ["press", "press"]
    assert plan.initial_state == {"power": "ON"}
    assert Verifier.from_specs(str(PANEL), "panel").check_plan(plan).verdict == "accepted"


def test_infeasible_without_a_goal_or_when_unreachable():
    p = FastDownwardProposer(str(PANEL))
    no_goal = p.propose(ProposalTask("panel", "do something"), [], None)
    assert isinstance(no_goal, Infeasible) and "goal" in no_goal.reason
    blocked = p.propose(ProposalTask("panel", "go to stage C", goal={"stage": "C"}), [], None)
    assert isinstance(blocked, Infeasible) and blocked.details["core"] == ["stage_steps"]
    bad = p.propose(ProposalTask("panel", "?", goal={"nope": 1}), [], None)
    assert isinstance(bad, Infeasible) and "nope" in bad.reason
