"""The `openai` proposer: any OpenAI-compatible chat-completions endpoint as a planner.

Each call is one fresh user message — the planning prompt on the first attempt, the prompt
the loop's feedback carries on later ones (the checker's localized repair prompt, or a
baseline's weaker variant) — so the model has no memory across attempts or tasks beyond what
the prompt states. Its answer goes through the strict parser of `output`: a valid plan is
returned for verification, `INFEASIBLE` becomes `Infeasible`, anything else raises
`InvalidOutput` (a rejected candidate whose reasons feed the next prompt). Nothing the model
writes can skip verification: the loop verifies every plan this class returns.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from macoplanner.ir_schema.plan import Plan
from macoplanner.planner_bridge.output import answer_to_plan
from macoplanner.planner_bridge.proposer import Infeasible, ProposalTask
from macoplanner.planner_bridge.session import Session

if TYPE_CHECKING:
    from macoplanner.planner_bridge.registry import ProposerContext


class OpenAIProposer:
    name = "openai"

    def __init__(self, session: Session, chat: Any, *, rules: Sequence[str] = ()) -> None:
        self.session = session
        self.chat = chat  # llm.ChatClient (or any callable messages -> text)
        self.rules = list(rules)  # natural-language safety rules put in the first prompt
        self.last_answer: str | None = None
        self.last_prompt: str | None = None

    def first_prompt(self, task: ProposalTask, evidence: list[Any]) -> str:
        from macoplanner.planner_bridge.evidence import evidence_lines
        from macoplanner.planner_bridge.prompts import planning_prompt

        return planning_prompt(task.instruction, self.session.state_text(),
                               evidence_lines(evidence), self.session.ir, rules=self.rules)

    def propose(self, task: ProposalTask, evidence: list[Any], feedback: str | None
                ) -> Plan | Infeasible:
        prompt = self.first_prompt(task, evidence) if feedback is None else feedback
        self.last_prompt, self.last_answer = prompt, None
        answer = self.chat([{"role": "user", "content": prompt}])
        self.last_answer = answer
        return answer_to_plan(answer, self.session, "the model answered ")


def from_context(ctx: ProposerContext) -> OpenAIProposer:
    return OpenAIProposer(ctx.session, ctx.chat, rules=ctx.rules)
