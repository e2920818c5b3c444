"""A dense vector index: exact top-L by dot product over L2-normalized rows.

Four manuals give a few thousand items, for which one numpy matrix product is both exact and
fast (sub-millisecond per query). At 10^6 items one would switch to an approximate index
(FAISS HNSW or IVF-PQ, or hnswlib) with the same `top(query, L)` contract.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Generic, TypeVar

T = TypeVar("T")


class VectorIndex(Generic[T]):
    def __init__(self, items: Sequence[T], vectors: Any):
        import numpy as np

        if len(items) != len(vectors):
            raise ValueError("one vector per item")
        self.items = list(items)
        self.vectors = np.asarray(vectors, dtype=np.float32).reshape(len(items), -1)

    def __len__(self) -> int:
        return len(self.items)

    def top(self, query: Any, limit: int) -> list[tuple[T, float]]:
        """The `limit` most similar items with their cosine similarity, best first; ties keep
        index order so results are deterministic."""
        import numpy as np

        if not self.items or limit <= 0:
            return []
        sims = self.vectors @ np.asarray(query, dtype=np.float32).reshape(-1)
        k = min(limit, len(self.items))
        order = np.lexsort((np.arange(len(sims)), -sims))[:k]
        return [(self.items[i], float(sims[i])) for i in order]
