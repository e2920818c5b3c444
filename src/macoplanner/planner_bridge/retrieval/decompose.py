"""Dec(q, m_t; I): an instruction and a device state → typed retrieval demands.

The default decomposer is deterministic and schema-constrained: it matches the instruction
against the IR's own vocabulary (control names, labels and aliases, state variables, procedure
titles, quantities with units) and emits at most one demand per type. The LLM decomposer sends
the paper's prompt (appendix A) and applies its post-processing: only PROC/SAFE/PARAM/REL, at
most one per type, absent types empty, duplicated or out-of-schema fields rejected.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import model as M

TYPES = ("proc", "safe", "param", "rel")
_WORD = re.compile(r"[a-z0-9]+")
_QUANTITY = re.compile(r"-?\d+(?:\.\d+)?\s*(?:hz|mw|w|v|s|sec|min|°c|degc|rpm|%|mm)\b", re.I)
_STOP = frozenset({"the", "a", "an", "to", "of", "and", "or", "then", "for", "on", "in", "at",
                   "with", "is", "be", "it", "its", "this", "that"})


@dataclass(frozen=True)
class Decomposition:
    demands: dict[str, list[str]]
    controls: frozenset[str] = field(default=frozenset())
    procedure: str | None = None


def words(text: str) -> set[str]:
    return {w for w in _WORD.findall(text.lower().replace("_", " ")) if w not in _STOP}


def state_text(state: Mapping[str, object]) -> str:
    return ", ".join(f"{k}={v}" for k, v in sorted(state.items()))


def mentioned_controls(q: str, device: M.Device) -> list[str]:
    """Controls the instruction names: by identifier, label or alias (whole words)."""
    ql = f" {' '.join(_WORD.findall(q.lower().replace('_', ' ')))} "
    found = []
    for c in device.controls:
        names = [c.name, c.label or "", *c.aliases]
        for n in names:
            phrase = " ".join(_WORD.findall(n.lower().replace("_", " ")))
            if phrase and f" {phrase} " in ql:
                found.append(c.name)
                break
    return found


def best_procedure(q: str, device: M.Device) -> M.Procedure | None:
    """The procedure whose title shares the most words with the instruction (Jaccard)."""
    qw = words(q)
    best, best_score = None, 0.0
    for p in device.procedures:
        tw = words(p.title)
        if not tw:
            continue
        s = len(qw & tw) / len(qw | tw)
        if s > best_score:
            best, best_score = p, s
    return best if best_score > 0 else None


def decompose(q: str, state: Mapping[str, object], device: M.Device) -> Decomposition:
    """The deterministic decomposer."""
    controls = mentioned_controls(q, device)
    proc = best_procedure(q, device)
    labels = {c.name: c.label or c.name for c in device.controls}
    ctl_text = ", ".join(f"{labels[c]} ({c})" for c in controls)
    st = state_text(state)
    demands: dict[str, list[str]] = {t: [] for t in TYPES}
    demands["proc"] = [f"procedure: {proc.title}" if proc else f"procedure to {q}"]
    demands["safe"] = [f"safety interlocks and forbidden actions for {ctl_text or q}"
                       + (f" when {st}" if st else "")]
    quantities = _QUANTITY.findall(q)
    ranged = [c for c in controls if (ctrl := device.control(c)) is not None
              and (ctrl.range is not None or K.of(ctrl.kind).dial)]
    if quantities or ranged:
        target = ", ".join(labels[c] for c in ranged) or q
        demands["param"] = [f"allowed range, unit and tolerance of {target}"
                            + (f" {' '.join(quantities)}" if quantities else "")]
    if controls:
        demands["rel"] = [f"location and neighbouring controls of {ctl_text}"]
    return Decomposition(demands, frozenset(controls), proc.name if proc else None)


# ------------------------------------------------------------------ LLM decomposer

DECOMPOSE_PROMPT = (
    "You are a retrieval planner for compiled manual knowledge. Given the user instruction "
    "{query} and the current device memory state {memoryState}, decompose the request into "
    "typed subqueries for procedure, safety, parameter, and relation retrieval. Each subquery "
    "should target one missing decision required for execution, and should prefer explicit "
    "control names, state variables, thresholds, and interlocks over generic paraphrases. Rank "
    "the subqueries by urgency and expected usefulness for planning. The required output "
    "format is: PROC: {{...}}; SAFE: {{...}}; PARAM: {{...}}; REL: {{...}}; Priority: {{...}}."
)

_FIELD = re.compile(r"\b(PROC|SAFE|PARAM|REL|Priority|[A-Za-z]+)\s*:\s*\{([^{}]*)\}")


class DecompositionError(ValueError):
    """The LLM's output is out of schema."""


def parse_decomposition(text: str) -> dict[str, list[str]]:
    """Post-processing of the paper's appendix table "Output validation"."""
    out: dict[str, list[str]] = {t: [] for t in TYPES}
    seen: set[str] = set()
    matches = list(_FIELD.finditer(text))
    if not matches:
        raise DecompositionError("no PROC/SAFE/PARAM/REL fields in the output")
    for m in matches:
        key, value = m.group(1), m.group(2).strip()
        if key == "Priority":
            continue
        if key not in ("PROC", "SAFE", "PARAM", "REL"):
            raise DecompositionError(f"out-of-schema field {key!r}")
        if key in seen:
            raise DecompositionError(f"duplicated field {key}")
        seen.add(key)
        if value and value.lower() not in ("none", "n/a", "-", "null", "[]"):
            out[key.lower()] = [value.strip("[]\"' ")]
    return out


def llm_decompose(q: str, state: Mapping[str, object], device: M.Device,
                  chat: Callable[[list[dict[str, str]]], str]) -> Decomposition:
    """The LLM decomposer; control targets still come from the IR's vocabulary."""
    prompt = DECOMPOSE_PROMPT.format(query=q, memoryState=state_text(state))
    demands = parse_decomposition(chat([{"role": "user", "content": prompt}]))
    controls = mentioned_controls(q + " " + " ".join(sum(demands.values(), [])), device)
    proc = best_procedure(q, device)
    return Decomposition(demands, frozenset(controls), proc.name if proc else None)
