"""Evidence-availability gating (paper §3.2.2, the paper's fixed settings).

Score(e, q, m) = α·Sim(e, q) + (1 − α)·App(e, m), α = 0.70; an item passes when no hard
predicate is contradicted (the veto comes first and cannot be compensated) and its best score
over the type's subqueries is ≥ τ = 0.55. App is the equal-weight fraction of satisfied checks;
checks that cannot be evaluated (unknown state, no target control) are omitted, and an item
with no evaluable check has App = 1.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

from macoplanner.ir_schema import expr as X
from macoplanner.planner_bridge.retrieval.items import Evidence

ALPHA = 0.70
TAU = 0.55

Holds = Callable[[X.Expr], bool | None]


@dataclass(frozen=True)
class Applicability:
    value: float
    hard_conflict: bool
    checks: tuple[tuple[str, bool], ...]  # (description, satisfied)


def applicability(e: Evidence, holds: Holds, targets: frozenset[str]) -> Applicability:
    """App(e, m_t) with the hard-conflict indicator C_h."""
    results: list[tuple[str, bool, bool]] = []
    for p in e.predicates:
        if p.kind == "control":
            if not targets or p.control is None:
                continue  # no target control identified: the check is omitted
            results.append((f"control {p.control}", p.control in targets, p.hard))
        elif p.condition is not None:
            v = holds(p.condition)
            if v is None:
                continue  # unknown in the current state: omitted, not failed
            results.append((X.to_text(p.condition), v, p.hard))
    hard = any(h and not ok for _, ok, h in results)
    if hard:
        value = 0.0
    elif results:
        value = sum(ok for _, ok, _ in results) / len(results)
    else:
        value = 1.0
    return Applicability(value, hard, tuple((d, ok) for d, ok, _ in results))


def score(sim: float, app: Applicability, alpha: float = ALPHA) -> float:
    return alpha * sim + (1 - alpha) * app.value


def gate(candidates: Iterable[tuple[Evidence, float]], holds: Holds, targets: frozenset[str],
         alpha: float = ALPHA, tau: float = TAU) -> list[tuple[Evidence, float, Applicability]]:
    """Ê_c: the candidates (item, best similarity) that pass the veto and the threshold,
    best score first."""
    out = []
    for e, sim in candidates:
        app = applicability(e, holds, targets)
        if app.hard_conflict:
            continue
        s = score(sim, app, alpha)
        if s >= tau:
            out.append((e, s, app))
    out.sort(key=lambda t: (-t[1], t[0].id))
    return out
