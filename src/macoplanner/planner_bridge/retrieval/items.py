"""IR items → typed evidence: K_proc, K_safe, K_param, K_rel (paper §3.2.2).

Each evidence item carries its text (the rendered IR item plus the manual lines it cites), its
provenance, and the applicability predicates H_e that gating checks against the device state:
state conditions (hard when contradicting them makes the item inapplicable, e.g. a procedure's
precondition) and the controls it concerns.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import model as M

EvidenceType = Literal["proc", "safe", "param", "rel", "chunk"]
TYPES: tuple[EvidenceType, ...] = ("proc", "safe", "param", "rel")
MANUAL_TEXT_CHARS = 600


@dataclass(frozen=True)
class Predicate:
    """One applicability check h ∈ H_e."""

    kind: Literal["state", "mode", "control"]
    condition: X.Expr | None = None  # state/mode checks
    control: str | None = None  # control checks
    hard: bool = False


@dataclass(frozen=True)
class Evidence:
    id: str
    type: EvidenceType
    device: str
    text: str
    file: str = ""
    lines: tuple[int, int] = (0, 0)
    quote: str | None = None
    predicates: tuple[Predicate, ...] = field(default=())


def _manual_lines(prov: M.Provenance | None, cache: dict[str, list[str]]) -> str:
    if prov is None or not prov.file:
        return ""
    if prov.file not in cache:
        try:
            cache[prov.file] = Path(prov.file).read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError):
            cache[prov.file] = []
    lines = cache[prov.file][prov.lines[0] - 1:prov.lines[1]]
    return " ".join(s.strip() for s in lines)[:MANUAL_TEXT_CHARS]


def _call_text(a: M.ActionCall) -> str:
    if a.primitive == "verify" and a.condition is not None:
        return f"verify({X.to_text(a.condition)})"
    if a.primitive == "wait" and a.seconds is not None:
        return f"wait({X.operand_text(a.seconds)})"
    args = [a.target or ""] + ([X.operand_text(a.value)] if a.value is not None else [])
    return f"{a.primitive}({', '.join(args)})"


def _state_preds(e: X.Expr | None, hard: bool) -> list[Predicate]:
    if e is None:
        return []
    return [Predicate("state", condition=e, hard=hard)]


def _pattern_controls(p: X.Pattern) -> list[str]:
    return [p.target.name] if isinstance(p.target, X.TargetName) else []


def evidence_items(device: M.Device) -> list[Evidence]:
    """Every typed evidence item of one device, in spec order."""
    cache: dict[str, list[str]] = {}
    out: list[Evidence] = []

    def add(id_: str, type_: EvidenceType, text: str, item: M.Item,
            preds: list[Predicate]) -> None:
        prov = item.provenance
        manual = _manual_lines(prov, cache)
        out.append(Evidence(
            id=id_, type=type_, device=device.name,
            text=text + (f" Manual: {manual}" if manual else ""),
            file=prov.file if prov else "", lines=prov.lines if prov else (0, 0),
            quote=prov.quote if prov else None, predicates=tuple(preds)))

    labels = {c.name: c.label or c.name for c in device.controls}
    for p in device.procedures:
        steps = "; ".join(f"{s.index}. {_call_text(s.action)}" for s in p.steps)
        text = f"Procedure {p.name} {p.title}."
        if p.pre is not None:
            text += f" Preconditions: {X.to_text(p.pre)}."
        text += f" Steps: {steps}."
        if p.post is not None:
            text += f" Result: {X.to_text(p.post)}."
        controls = list(dict.fromkeys(s.action.target for s in p.steps if s.action.target))
        preds = _state_preds(p.pre, hard=True) + [Predicate("control", control=c)
                                                 for c in controls]
        add(p.name, "proc", text, p, preds)
    for s in device.safety:
        forbid = ", ".join(X.pattern_text(f) for f in s.forbid)
        text = f"Safety {s.name}: when {X.to_text(s.trigger)} do not {forbid}."
        preds = _state_preds(s.trigger, hard=False) + [
            Predicate("control", control=c) for f in s.forbid for c in _pattern_controls(f)]
        add(s.name, "safe", text, s, preds)
    for r in device.rules:
        text = f"Rule {r.name}: {r.formula}."
        preds = [Predicate("control", control=c) for a in r.args
                 for at in X.atoms_of(a) if isinstance(at, X.Pattern)
                 for c in _pattern_controls(at)]
        add(r.name, "safe", text, r, preds)
    for f in device.fsms:
        edges = "; ".join(
            f"{', '.join(t.sources)} -> {t.target} on "
            f"{X.pattern_text(t.trigger) if t.trigger else 'auto'}"
            + (f" when {X.to_text(t.guard)}" if t.guard else "") for t in f.transitions)
        add(f.name, "safe", f"Safety FSM {f.name}: legal mode changes {edges}.", f, [])
    for p in device.parameters:
        text = (f"Parameter {p.name}: range [{X.fmt_number(p.interval[0])}, "
                f"{X.fmt_number(p.interval[1])}] {p.unit or ''}")
        if p.nominal is not None:
            text += f", nominal {X.operand_text(p.nominal)}"
        if p.tolerance is not None:
            text += f", tolerance {X.operand_text(p.tolerance)}"
        if p.applies_to:
            text += f", for {labels.get(p.applies_to, p.applies_to)} ({p.applies_to})"
        if p.cue:
            text += f". Verify: {p.cue}"
        preds = [Predicate("control", control=p.applies_to)] if p.applies_to in labels else []
        add(p.name, "param", text + ".", p, preds)
    for i, r in enumerate(device.relations):
        text = (f"Relation: {labels.get(r.source, r.source)} ({r.source}) {r.relation} "
                f"{labels.get(r.target, r.target)} ({r.target}).")
        preds = [Predicate("control", control=n) for n in (r.source, r.target) if n in labels]
        add(f"rel{i + 1}:{r.source}:{r.relation}:{r.target}", "rel", text, r, preds)
    for c in device.controls:
        text = f"Control {c.name}: {c.kind} labelled '{c.label or c.name}'"
        if c.aliases:
            text += f" (also: {', '.join(c.aliases)})"
        if c.positions:
            text += f", positions {', '.join(c.positions)}"
        if c.geometry.at:
            text += (f", at x={X.fmt_number(c.geometry.at[0])} "
                     f"y={X.fmt_number(c.geometry.at[1])} {c.geometry.at_unit or ''}")
        add(f"control:{c.name}", "rel", text + ".", c, [Predicate("control", control=c.name)])
    return out
