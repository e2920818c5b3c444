"""A proposer that hands over to another when the first gives up.

The default of `macoplanner plan`: the manual's procedures first (they are what an operator
would do), Fast Downward when no procedure fits the state. Once the first proposer answers
`Infeasible` it is not asked again; every later attempt goes to the second, which starts
afresh (feedback about the first one's plans is not about its own) and then gets the loop's
feedback on its own candidates.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from macoplanner.ir_schema.plan import Plan
from macoplanner.planner_bridge.proposer import Infeasible, ProposalTask

if TYPE_CHECKING:
    from macoplanner.planner_bridge.registry import ProposerContext


class Fallback:
    def __init__(self, first: Any, second: Any) -> None:
        self.first = first
        self.second = second
        self.exhausted = False
        self.second_started = False
        self.handover: str | None = None  # why the first proposer gave up
        self.told = False  # whether an answer has reported the handover yet
        self.name = f"{first.name}|{second.name}"
        self.last_name: str | None = None
        self.last_source: str | None = None
        self.last_answer: str | None = None
        self.last_prompt: str | None = None

    def propose(self, task: ProposalTask, evidence: list[Any], feedback: str | None
                ) -> Plan | Infeasible:
        if not self.exhausted:
            out = self._call(self.first, task, evidence, feedback)
            if not isinstance(out, Infeasible):
                return out
            self.exhausted = True
            self.handover = out.reason
        fresh = feedback if self.second_started else None
        self.second_started = True
        out = self._call(self.second, task, evidence, fresh)
        if self.handover is not None and not self.told:
            self.told = True  # the first answer after the handover says why it happened
            if isinstance(out, Infeasible):
                return Infeasible(f"{self.first.name}: {self.handover}; {self.second.name}: "
                                  f"{out.reason}", dict(out.details))
            note = f"after {self.first.name} gave up"
            self.last_source = f"{self.last_source}, {note}" if self.last_source else note
        return out

    def _call(self, p: Any, task: Any, evidence: Any, feedback: Any) -> Any:
        self.last_name = p.name
        try:
            return p.propose(task, evidence, feedback)
        finally:
            self.last_name = getattr(p, "last_name", None) or p.name
            self.last_source = getattr(p, "last_source", None)
            self.last_answer = getattr(p, "last_answer", None)
            self.last_prompt = getattr(p, "last_prompt", None)


def default_chain(ctx: ProposerContext) -> Fallback:
    """The manual's procedures first; then the matching procedure behind a planned prefix
    that reaches its precondition; then Fast Downward straight to the goal."""
    from macoplanner.planner_bridge.procedure import PrerequisiteProposer, from_context
    from macoplanner.planner_bridge.registry import make

    fd = make("fast-downward", ctx)
    first = Fallback(from_context(ctx), PrerequisiteProposer(ctx.session, ctx.matched, fd,
                                                             ctx.goal))
    return Fallback(first, fd)
