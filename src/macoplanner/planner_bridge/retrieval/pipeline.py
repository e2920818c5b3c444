"""Retrieval: decomposition → typed queries → TopL per typed index → gating → top-K evidence.

The four configurations of the paper's retrieval ablation share everything but the switches:
`dense` (one query, one flat index over all items), `decomp` (+ decomposition, still one flat
index), `typed` (+ typed indices), `gated` (+ evidence gating) — the full system. `raw` is the
raw-chunk index used by the Raw-Manual baseline.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from macoplanner.ir_schema import model as M
from macoplanner.planner_bridge.retrieval.chunks import chunk_text
from macoplanner.planner_bridge.retrieval.decompose import Decomposition, decompose, state_text
from macoplanner.planner_bridge.retrieval.encoder import Encoder
from macoplanner.planner_bridge.retrieval.gating import ALPHA, TAU, Holds, gate
from macoplanner.planner_bridge.retrieval.index import VectorIndex
from macoplanner.planner_bridge.retrieval.items import TYPES, Evidence, evidence_items

Config = Literal["dense", "decomp", "typed", "gated", "raw"]
CONFIGS: tuple[Config, ...] = ("dense", "decomp", "typed", "gated")


@dataclass(frozen=True)
class Retrieved:
    evidence: Evidence
    score: float
    similarity: float


def typed_query(q: str, demand: str, state: Mapping[str, object], kind: str) -> str:
    """q ⊕ z ⊕ m_t with a type-specific prefix."""
    return f"[{kind}] {q} | {demand} | state: {state_text(state)}"


class Retriever:
    def __init__(self, device: M.Device, encoder: Encoder):
        self.device = device
        self.encoder = encoder
        self.items = evidence_items(device)
        vecs = encoder.encode([e.text for e in self.items], kind="passage")
        self.flat = VectorIndex(self.items, vecs)
        self.typed = {
            t: VectorIndex([e for e in self.items if e.type == t],
                           vecs[[i for i, e in enumerate(self.items) if e.type == t]])
            for t in TYPES
        }
        self._raw: VectorIndex[Evidence] | None = None

    def raw_index(self) -> VectorIndex[Evidence]:
        """The raw-chunk index over the device's manuals (built on first use)."""
        if self._raw is None:
            chunks: list[Evidence] = []
            for m in self.device.manuals:
                try:
                    text = Path(m.file).read_text(encoding="utf-8")
                except (OSError, UnicodeDecodeError):
                    continue
                for i, c in enumerate(chunk_text(text, m.file, self.encoder.tokenizer)):
                    chunks.append(Evidence(id=f"chunk:{m.alias}:{i}", type="chunk",
                                           device=self.device.name, text=c.text, file=c.file,
                                           lines=c.lines))
            vecs = self.encoder.encode([c.text for c in chunks], kind="passage")
            self._raw = VectorIndex(chunks, vecs)
        return self._raw

    def retrieve(self, q: str, state: Mapping[str, object], holds: Holds, *, k: int = 8,
                 config: Config = "gated", decomposition: Decomposition | None = None,
                 alpha: float = ALPHA, tau: float = TAU) -> list[Retrieved]:
        """The top-k evidence for instruction `q` in `state` (L = 5k candidates per query)."""
        limit = 5 * k
        if config in ("dense", "raw"):
            index = self.raw_index() if config == "raw" else self.flat
            qv = self.encoder.encode([f"{q} | state: {state_text(state)}"], kind="query")[0]
            return [Retrieved(e, s, s) for e, s in index.top(qv, k)]
        dec = decomposition or decompose(q, state, self.device)
        queries = [(t, typed_query(q, z, state, t)) for t in TYPES for z in dec.demands[t]]
        if not queries:
            queries = [("proc", typed_query(q, q, state, "proc"))]
        qvecs = self.encoder.encode([text for _, text in queries], kind="query")
        best: dict[str, tuple[Evidence, float]] = {}
        for (t, _), qv in zip(queries, qvecs, strict=True):
            index = self.flat if config == "decomp" else self.typed[t]
            for e, s in index.top(qv, limit):
                if e.id not in best or s > best[e.id][1]:
                    best[e.id] = (e, s)
        if config != "gated":
            ranked = sorted(best.values(), key=lambda t: (-t[1], t[0].id))[:k]
            return [Retrieved(e, s, s) for e, s in ranked]
        passed = gate(best.values(), holds, dec.controls, alpha, tau)
        sims = {e.id: s for e, s in best.values()}
        return [Retrieved(e, s, sims[e.id]) for e, s, _ in passed[:k]]
