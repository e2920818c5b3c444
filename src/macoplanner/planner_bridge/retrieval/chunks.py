"""Manual chunking by the encoder's own tokenizer: 512-token windows with a 64-token overlap.

Each chunk keeps its provenance (manual file, first and last line), so raw-chunk evidence can be
cited and scored like compiled items.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

CHUNK_TOKENS = 512
OVERLAP_TOKENS = 64


@dataclass(frozen=True)
class Chunk:
    file: str
    lines: tuple[int, int]
    text: str


def chunk_text(text: str, file: str, tokenizer: Any, size: int = CHUNK_TOKENS,
               overlap: int = OVERLAP_TOKENS) -> list[Chunk]:
    """Split `text` into windows of `size` tokens advancing by `size - overlap`."""
    if not 0 <= overlap < size:
        raise ValueError("overlap must be smaller than the chunk size")
    enc = tokenizer(text, return_offsets_mapping=True, add_special_tokens=False,
                    truncation=False, verbose=False)
    offsets: list[tuple[int, int]] = [tuple(o) for o in enc["offset_mapping"]]
    if not offsets:
        return []
    line_starts = [0] + [i + 1 for i, ch in enumerate(text) if ch == "\n"]

    def line_of(pos: int) -> int:
        lo, hi = 0, len(line_starts) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if line_starts[mid] <= pos:
                lo = mid
            else:
                hi = mid - 1
        return lo + 1

    out: list[Chunk] = []
    step = size - overlap
    start = 0
    while True:
        window = offsets[start:start + size]
        a, b = window[0][0], window[-1][1]
        out.append(Chunk(file, (line_of(a), line_of(max(a, b - 1))), text[a:b]))
        if start + size >= len(offsets):
            break
        start += step
    return out
