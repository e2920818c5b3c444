"""Proposers by name: one registry, in the manner of unified-planning's engine factory.

A proposer is registered under a name with the module that builds it; the module is imported
only when that proposer is asked for, so `plan --help` and the light proposers never pay for
Fast Downward or an HTTP client, and a proposer whose extra is not installed is reported as
unavailable instead of failing on import. Every factory takes the same `ProposerContext`, so
the verb needs no per-proposer wiring; a new proposer is one entry in `REGISTRY`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from macoplanner.planner_bridge.proposer import Proposer


@dataclass(frozen=True)
class ProposerContext:
    """What any proposer may be built from.

    `matched` is the manual procedure that retrieval ranked first for the instruction, `chat`
    an OpenAI-compatible client (for the LLM proposers), `rules` the safety rules quoted in
    an LLM prompt, `script` the answers of a scripted proposer, `specs` the spec paths (Fast
    Downward reads them itself).
    """

    session: Any
    specs: Sequence[str] = ()
    goal: Any = None
    matched: str | None = None
    chat: Any = None
    rules: Sequence[str] = ()
    script: Any = None


class ProposerUnavailable(Exception):
    """The proposer is not part of this installation (its extra is missing) or cannot be
    built from this context (e.g. no script given); the message says what to do."""


@dataclass(frozen=True)
class Entry:
    """A registered proposer: `module:function` builds it from a `ProposerContext`."""

    factory: str
    help: str
    needs: tuple[str, ...] = field(default=())  # context fields that must not be None
    extra: str | None = None  # the optional dependency group it needs
    label: str | None = None  # how reports name it, when not by its registered name

    def build(self, name: str, ctx: ProposerContext) -> Proposer:
        module, _, function = self.factory.partition(":")
        try:
            make: Callable[[ProposerContext], Proposer] = getattr(
                importlib.import_module(module), function)
        except ImportError as e:
            hint = f"; pip install 'macoplanner[{self.extra}]'" if self.extra else ""
            raise ProposerUnavailable(f"the {name} proposer is not available in this "
                                      f"installation ({e}){hint}") from None
        return make(ctx)


REGISTRY: dict[str, Entry] = {
    "auto": Entry("macoplanner.planner_bridge.chain:default_chain",
                  "the manual's procedure; then the procedure behind a planned prefix that "
                  "reaches its precondition; then Fast Downward to the goal", extra="pddl",
                  label="procedure, then fast-downward"),
    "procedure": Entry("macoplanner.planner_bridge.procedure:from_context",
                       "the manual's procedure that fits the state"),
    "fast-downward": Entry("macoplanner.planner_bridge.fast_downward:from_context",
                           "Fast Downward on the exported PDDL", extra="pddl"),
    "openai": Entry("macoplanner.planner_bridge.openai_proposer:from_context",
                    "an OpenAI-compatible LLM endpoint", ("chat",), extra="llm"),
    "scripted": Entry("macoplanner.planner_bridge.scripted:from_context",
                      "answers read from files, in turn", ("script",)),
}


def names() -> tuple[str, ...]:
    return tuple(REGISTRY)


def make(name: str, ctx: ProposerContext) -> Proposer:
    """The proposer registered as `name`, built from `ctx`; `KeyError` for an unknown name."""
    entry = REGISTRY[name]
    missing = [n for n in entry.needs if getattr(ctx, n) is None]
    if missing:
        raise ProposerUnavailable(f"the {name} proposer needs {', '.join(missing)}")
    return entry.build(name, ctx)


def label(name: str) -> str:
    """How reports name the proposer registered as `name`."""
    return REGISTRY[name].label or name
