"""Proposers by name: every registered proposer builds from one context and proposes a plan
that the verifier then judges; unknown names and missing needs are refused, not guessed."""

from __future__ import annotations

from pathlib import Path

import pytest

from macoplanner.ir_schema.plan import Plan
from macoplanner.planner_bridge import registry
from macoplanner.planner_bridge.proposer import ProposalTask, Proposer
from macoplanner.planner_bridge.registry import ProposerContext, ProposerUnavailable, make
from macoplanner.planner_bridge.session import open_session

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def ctx() -> ProposerContext:
    session = open_session([str(ROOT / "specs")], "generator",
                           {"engine": "RUNNING", "load": "ON"})
    return ProposerContext(session=session, specs=[str(ROOT / "specs")],
                           matched="TG_03", script=[("stop.json", _stop_plan())])


def _stop_plan() -> Plan:
    return Plan.model_validate({"device": "generator", "steps": [
        {"action": "toggle", "target": "LOAD_SWITCH", "value": "OFF"},
        {"action": "press", "target": "OFF_BUTTON"}]})


def test_every_registered_proposer_builds(ctx: ProposerContext) -> None:
    chat_ctx = ProposerContext(**{**ctx.__dict__, "chat": lambda messages: "INFEASIBLE"})
    for name in registry.names():
        p = make(name, chat_ctx)
        assert isinstance(p, Proposer), name


def test_a_need_the_context_lacks_is_refused(ctx: ProposerContext) -> None:
    with pytest.raises(ProposerUnavailable, match="needs chat"):
        make("openai", ctx)
    with pytest.raises(KeyError):
        make("nosuch", ctx)


def test_proposers_from_the_registry_propose(ctx: ProposerContext) -> None:
    task = ProposalTask(device="generator", instruction="stop the generator",
                        initial_state={"engine": "RUNNING", "load": "ON"})
    scripted = make("scripted", ctx).propose(task, [], None)
    assert isinstance(scripted, Plan) and scripted.steps[1].target == "OFF_BUTTON"
    procedure = make("procedure", ctx).propose(task, [], None)
    assert isinstance(procedure, Plan), procedure
    assert [s.target for s in procedure.steps][:1] == ["LOAD_SWITCH"]  # TG-03: unload first


def test_a_missing_module_is_unavailable_not_a_crash(ctx: ProposerContext,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(registry.REGISTRY, "ghost",
                        registry.Entry("macoplanner.planner_bridge.no_such_module:make", "x"))
    with pytest.raises(ProposerUnavailable, match="not available"):
        make("ghost", ctx)


def test_the_plan_verb_offers_exactly_the_registered_proposers() -> None:
    from macoplanner.cli import plan

    assert registry.names() == plan.PROPOSERS
