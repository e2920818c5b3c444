"""Simultaneous effects as generated straight-line Python (the rollout's fast path).

`source(name, effects, limited)` writes a function `name(s, A, base, hits)` that evaluates
every effect's `when` and value on `s` and writes the results over `base` (copy-on-write,
returning `base` itself when no value changes) — the semantics of `rollout.effects` in
two-valued logic, written with the code generator of `conditions` (`python_source`,
`term_source`), so conditions and values mean here what they mean everywhere. The slots in
`limited` (those with a parameter or range limit) that an applying effect writes are appended
to `hits`, so the caller checks exactly the values `rollout.effects` would check. It applies
only when every variable is written by at most one effect; otherwise (two `=` on one
variable, `=` with `+=`, several `+=`) it returns None and the rollout uses `rollout.effects`,
which also reports the conflicts. Effects are given as (slot, op, value term, lowered `when`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from macoplanner.compiler.semantics.conditions import python_source, term_source


def source(name: str, effects: Sequence[tuple[int, str, Any, Any]],
           limited: frozenset[int] = frozenset()) -> str | None:
    slots = [e[0] for e in effects]
    if len(set(slots)) != len(slots):
        return None
    lines = [f"def {name}(s, A, base, hits):"]
    # all values first (they read s, never what this step writes), then the writes
    for k, (slot, op, value, when) in enumerate(effects):
        expr = term_source(value)
        if op == "+=":
            expr = f"s[{slot}] + {expr}"
        elif op == "-=":
            expr = f"s[{slot}] - {expr}"
        hit = f"\n        hits.append({slot})" if slot in limited else ""
        if when is not None:
            lines.append(f"    if {python_source(when)}:\n        v{k} = {expr}{hit}")
            lines.append(f"    else:\n        v{k} = base[{slot}]")
        else:
            lines.append(f"    v{k} = {expr}" + (f"\n    hits.append({slot})" if hit else ""))
    lines.append("    new = base")
    for k, (slot, _op, _value, _when) in enumerate(effects):
        lines.append(f"    if new[{slot}] != v{k}:")
        lines.append("        if new is base:")
        lines.append("            new = base.copy()")
        lines.append(f"        new[{slot}] = v{k}")
    lines.append("    return new")
    return "\n".join(lines)


def compile_effects(effects: Sequence[tuple[int, str, Any, Any]],
                    limited: frozenset[int] = frozenset()) -> Any:
    """The generated function, or None where `source` declines."""
    src = source("fx", effects, limited)
    if src is None:
        return None
    ns: dict[str, Any] = {"__builtins__": {"float": float}}
    exec(compile(src, "<effects>", "exec"), ns)
    return ns["fx"]
