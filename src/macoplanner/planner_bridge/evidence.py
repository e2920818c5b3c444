"""E_t for one task: decomposition, typed retrieval and gating over the session's x0.

A thin layer over `retrieval`: it picks the decomposer (deterministic by default; the LLM
decomposer with the paper's prompt when asked — if its answer is out of schema or the call
fails, the deterministic decomposition is used and the report says so), evaluates App()
with the checker over Abs(m_t), and renders evidence for prompts and reports. Encoders and
retrievers are memoized per process: loading the model dominates a run's start-up.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from macoplanner.planner_bridge.session import Session

_ENCODERS: dict[tuple[str, str], Any] = {}
_RETRIEVERS: dict[tuple[int, int], Any] = {}


def quiet_models() -> None:
    """No download progress bars or load chatter on a command's stderr."""
    import os

    os.environ.setdefault("HF_HUB_DISABLE_PROGRESS_BARS", "1")
    os.environ.setdefault("TRANSFORMERS_VERBOSITY", "error")
    os.environ.setdefault("TOKENIZERS_PARALLELISM", "false")
    try:
        from transformers.utils import logging as hf_logging

        hf_logging.disable_progress_bar()
        hf_logging.set_verbosity_error()
    except ImportError:
        pass


def encoder(model: str, cache_dir: Path | None = None) -> Any:
    from macoplanner.planner_bridge.retrieval.encoder import Encoder

    quiet_models()
    key = (model, str(cache_dir))
    if key not in _ENCODERS:
        _ENCODERS[key] = Encoder(model, cache_dir=cache_dir)
    return _ENCODERS[key]


def retriever(session: Session, enc: Any) -> Any:
    from macoplanner.planner_bridge.retrieval.pipeline import Retriever

    key = (id(session.ir), id(enc))
    hit = _RETRIEVERS.get(key)
    if hit is None or hit.device is not session.ir:
        hit = _RETRIEVERS[key] = Retriever(session.ir, enc)
    return hit


class EvidenceSet(list[Any]):
    """E_t: the retrieved items (`retrieval.pipeline.Retrieved`, best first) — a list, as the
    `Proposer` protocol has it — and how they were obtained."""

    def __init__(self, items: Sequence[Any], config: str, decomposer: str,
                 demands: Mapping[str, list[str]] | None = None,
                 procedure_similarity: dict[str, float] | None = None) -> None:
        super().__init__(items)
        self.config = config
        self.decomposer = decomposer
        self.demands = dict(demands or {})
        self.procedure_similarity = dict(procedure_similarity or {})

    @property
    def items(self) -> list[Any]:
        return list(self)

    def lines(self) -> list[str]:
        return evidence_lines(self)

    def to_json(self) -> list[dict[str, Any]]:
        return [{"id": r.evidence.id, "type": r.evidence.type, "score": round(r.score, 4),
                 "similarity": round(r.similarity, 4), "file": r.evidence.file,
                 "lines": list(r.evidence.lines), "text": r.evidence.text} for r in self]


def evidence_lines(evidence: Sequence[Any]) -> list[str]:
    """One line per item for prompts: type, the item's text, where the manual says it."""
    return [line_of(getattr(r, "evidence", r)) for r in evidence]


def line_of(e: Any) -> str:
    where = ""
    if e.file:
        a, b = e.lines
        where = f" [{e.file}:{a}]" if a == b else f" [{e.file}:{a}-{b}]"
    text = " ".join(e.text.split())
    if e.type == "chunk":
        return f"(manual excerpt){where} {text}"
    return f"({e.type}) {text}{where}"


def retrieve(session: Session, query: str, enc: Any, *, k: int = 8, config: str = "gated",
             decomposer: str = "deterministic",
             chat: Callable[[Sequence[Mapping[str, str]]], str] | None = None) -> EvidenceSet:
    """Retrieve E_t for `query` in the session's state (`config`: dense, decomp, typed,
    gated or raw)."""
    from macoplanner.planner_bridge.retrieval.decompose import (
        DecompositionError,
        decompose,
        llm_decompose,
    )

    r = retriever(session, enc)
    m_t = session.given_state()
    dec = None
    used = "none"
    if config in ("decomp", "typed", "gated"):
        used = "deterministic"
        if decomposer == "llm":
            if chat is None:
                raise ValueError("the LLM decomposer needs a chat endpoint")
            try:
                dec = llm_decompose(query, m_t, session.ir, chat)
                used = "llm"
            except DecompositionError as e:
                used = f"deterministic (the LLM decomposition was rejected: {e})"
            except Exception as e:  # the endpoint failed: retrieval still works without it
                used = f"deterministic (the LLM decomposer failed: {type(e).__name__})"
        if dec is None:
            dec = decompose(query, m_t, session.ir)
    items = r.retrieve(query, m_t, session.holds(), k=k, config=config,  # type: ignore[arg-type]
                       decomposition=dec)
    qv = enc.encode([query], kind="query")[0]
    sims = {e.id: s for e, s in r.typed["proc"].top(qv, len(r.typed["proc"]))}
    return EvidenceSet(list(items), config, used, dict(dec.demands) if dec else {}, sims)
