"""The `scripted` proposer: plays candidate plans from files, one file per attempt.

A `.json` file is a plan.json document (read and schema-checked up front: a broken file is
bad input, exit 2); any other file is read as a model's answer and goes through the same
strict parser as the `openai` proposer — so recorded LLM transcripts, malformed output
included, can be replayed offline. When the files run out, the answer is `Infeasible`. Like
every candidate, a scripted plan is verified from the run's `--state`: a plan file's own
`initial_state` is replaced by it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from macoplanner.ir_schema.plan import Plan
from macoplanner.planner_bridge.output import answer_to_plan
from macoplanner.planner_bridge.proposer import Infeasible, ProposalTask
from macoplanner.planner_bridge.session import Session

if TYPE_CHECKING:
    from macoplanner.planner_bridge.registry import ProposerContext


def read_script(paths: Sequence[str]) -> list[tuple[str, Any]]:
    """(path, Plan or text) per file; the checker's `InputError` for unreadable/invalid JSON."""
    from macoplanner.compiler.semantics.plans import InputError, Issue, load_plan

    out: list[tuple[str, Any]] = []
    for p in paths:
        if p.endswith(".json"):
            plan, _ = load_plan(p)
            out.append((p, plan))
            continue
        try:
            out.append((p, Path(p).read_text(encoding="utf-8")))
        except (OSError, UnicodeDecodeError) as e:
            raise InputError([Issue("E100", f"cannot read {p}: {e}")], p) from None
    return out


class ScriptedProposer:
    name = "scripted"

    def __init__(self, session: Session, script: Sequence[tuple[str, Any]]) -> None:
        self.session = session
        self.script = list(script)
        self.position = 0
        self.last_answer: str | None = None
        self.last_source: str | None = None

    def propose(self, task: ProposalTask, evidence: list[Any], feedback: str | None
                ) -> Plan | Infeasible:
        if self.position >= len(self.script):
            return Infeasible(f"the script has no more plans ({len(self.script)} played)")
        path, item = self.script[self.position]
        self.position += 1
        self.last_source = path
        if not isinstance(item, str):
            self.last_answer = None
            return item
        self.last_answer = item
        return answer_to_plan(item, self.session, f"{path}: ")


def from_context(ctx: ProposerContext) -> ScriptedProposer:
    return ScriptedProposer(ctx.session, ctx.script)
