"""Compare IR by meaning, not by position.

Two parses of differently laid-out text (the source and its `fmt` output, say) give IR that
differs only in spans. `semantic_dump` is the JSON-like form without any of them, so
`semantic_dump(a) == semantic_dump(b)` says "the same spec".
"""

from __future__ import annotations

import dataclasses
from typing import Any

from pydantic import BaseModel

from macoplanner.ir_schema.span import Span


def _is_span_key(key: object) -> bool:
    return isinstance(key, str) and (key in ("span", "spans") or key.endswith("_span"))


def _strip(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _strip(v) for k, v in data.items() if not _is_span_key(k)}
    if isinstance(data, list | tuple):
        return [_strip(v) for v in data]
    return data


def semantic_dump(obj: Any) -> Any:
    """Dump `obj` (a pydantic model, a dataclass such as a parsed block, or lists, tuples and
    dicts of them) to plain data, dropping every `span`, `spans` and `*_span` key and every
    Span value."""
    if isinstance(obj, Span):
        return None
    if isinstance(obj, BaseModel):
        return _strip(obj.model_dump(mode="json"))
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: semantic_dump(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not _is_span_key(f.name)}
    if isinstance(obj, dict):
        return {k: semantic_dump(v) for k, v in obj.items() if not _is_span_key(k)}
    if isinstance(obj, list | tuple):
        return [semantic_dump(v) for v in obj]
    return obj
