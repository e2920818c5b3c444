"""The proposer interface: anything that turns a task into a candidate plan.

A proposer — an LLM, a procedure instantiator, Fast Downward, a script — only *proposes*:
every plan it returns is verified by the checker before anything moves, and the verifier's
violations come back as `feedback` for a repair (docs/design.md). Proposers therefore need no
knowledge of the rules' semantics; they are judged only by the checker's verdict.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from macoplanner.ir_schema.plan import Plan, Scalar


@dataclass(frozen=True)
class ProposalTask:
    """What is asked of a proposer.

    `instruction` is the operator's request in words; `goal` (a `variable: value` map or a
    condition in the spec's syntax, as in task.json) is there when the request has been made
    precise. `initial_state` is a partial map of state variables (the spec's defaults fill in
    the rest).
    """

    device: str
    instruction: str = ""
    initial_state: dict[str, Scalar] = field(default_factory=dict)
    goal: dict[str, Scalar] | str | None = None


@dataclass(frozen=True)
class Infeasible:
    """The proposer's answer that it cannot propose a plan, and why (in words)."""

    reason: str
    details: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Proposer(Protocol):
    """`propose` returns a candidate plan or `Infeasible`.

    `evidence` is what retrieval found for the task (manual chunks, typed IR items); a
    proposer may ignore it. `feedback` is the verifier's localized report on the previous
    candidate (None for the first call), so a proposer can repair rather than start over.
    """

    name: str

    def propose(self, task: ProposalTask, evidence: list[Any],
                feedback: str | None) -> Plan | Infeasible: ...
