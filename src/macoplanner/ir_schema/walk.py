"""Every value inside an IR object, for the passes that look for one kind of node anywhere
(the units a device writes, the constants its conditions compare with)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from macoplanner.ir_schema import ltlf


def nodes(obj: Any) -> Iterator[Any]:
    """`obj` and everything in it, depth first: a model's fields, tuple, list and dict
    values, and the typed atoms of an LTLf formula (a tree, not a model)."""
    stack = [obj]
    while stack:
        o = stack.pop()
        yield o
        if isinstance(o, ltlf.Formula):
            stack.extend(e for e in ltlf.atom_exprs(o).values() if e is not None)
        elif isinstance(o, tuple | list):
            stack.extend(reversed(o))
        elif isinstance(o, dict):
            stack.extend(reversed(list(o.values())))
        elif hasattr(type(o), "model_fields"):
            stack.extend(getattr(o, n) for n in reversed(list(type(o).model_fields)))
