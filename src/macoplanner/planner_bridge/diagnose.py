"""Why a goal is unreachable: the bare action model, and the minimal sets of blocking rules.

* Bare action model: only the device's own `requires` (what the controller refuses); rules,
  safety clauses, parameter limits and Safety FSMs relaxed. Unreachable there = outside what
  the device can do at all; no rule is to blame.
* Blocking sets: the minimal sets B of constraint ids such that relaxing B (enforcing all the
  others) makes the goal reachable — minimal correction sets. Each check re-solves the task
  with the set relaxed (`refine.solve`, which returns either a verified plan or a *core*: a
  set of constraints that on its own makes the goal unreachable). Every correction set must
  contain an element of every core, so the search branches on the elements of the core that
  defeated the last candidate, breadth first by size (which keeps the sets found minimal).
  Cores are first shrunk by deletion, and a candidate that leaves a known core intact is
  refuted without exploring.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from macoplanner.compiler.pddl.explore import constraints_of
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.planner_bridge import refine

MAX_SIZE = 3
MAX_CHECKS = 80


@dataclass
class Witness:
    """A plan that reaches the goal once `relaxed` is lifted, and what it violates."""

    relaxed: tuple[str, ...]
    actions: list[Action]
    findings: list[Any]


@dataclass
class Diagnosis:
    bare_reachable: bool
    bare_plan: list[Action] | None = None
    blocking: list[list[str]] = field(default_factory=list)
    witnesses: list[Witness] = field(default_factory=list)
    cores: list[frozenset[str]] = field(default_factory=list)
    truncated: bool = False  # the search budget ran out: more sets may exist
    checks: int = 0


class _Search:
    def __init__(self, linked: Any, x0: list[Any], goal: Any, extra: Any,
                 universe: frozenset[str], max_checks: int, max_nodes: int) -> None:
        self.max_nodes = max_nodes
        self.linked = linked
        self.x0 = x0
        self.goal = goal
        self.extra = extra
        self.U = universe
        self.cores: list[frozenset[str]] = []
        self.checks = 0
        self.max_checks = max_checks

    def check(self, allowed: frozenset[str]) -> refine.Outcome | None:
        """Solve with only `allowed` enforced; None once the budget is spent."""
        if self.checks >= self.max_checks:
            return None
        self.checks += 1
        return refine.solve(self.linked, self.x0, self.goal, allowed,
                            extra_values=self.extra, max_nodes=self.max_nodes)

    def shrink(self, core: frozenset[str]) -> frozenset[str]:
        """Deletion-based core minimization (each test is a small exploration)."""
        for c in sorted(core):
            if c not in core or len(core) == 1:
                continue
            out = self.check(core - {c})
            if out is None:
                break
            if not out.reachable:
                core = out.enforced
        return core

    def refuted(self, relaxed: frozenset[str]) -> bool:
        return any(not (core & relaxed) for core in self.cores)


def diagnose(linked: Any, x0: list[Any], goal: Any, *, core: frozenset[str] | None = None,
             extra_values: dict[str, list[float]] | None = None, max_size: int = MAX_SIZE,
             max_checks: int = MAX_CHECKS, max_nodes: int = refine.MAX_NODES) -> Diagnosis:
    """Diagnose an unreachable goal (`core`: a core already known, e.g. from the solve)."""
    U = frozenset(constraints_of(linked.cd))
    search = _Search(linked, x0, goal, extra_values, U, max_checks, max_nodes)
    bare = refine.solve(linked, x0, goal, frozenset(), extra_values=extra_values,
                        max_nodes=max_nodes)
    out = Diagnosis(bare.reachable, bare.actions)
    if not bare.reachable:
        return out
    if core is None:
        first = search.check(U)
        if first is None or first.reachable:
            return out
        core = first.enforced
    search.cores.append(search.shrink(core))
    solutions: list[frozenset[str]] = []
    frontier: list[frozenset[str]] = [frozenset()]
    seen: set[frozenset[str]] = set()
    truncated = False
    while frontier:
        nxt: list[frozenset[str]] = []
        for relaxed in frontier:
            if any(s <= relaxed for s in solutions):
                continue
            blocker = next((c for c in search.cores if not (c & relaxed)), None)
            if blocker is None:
                res = search.check(U - relaxed)
                if res is None:
                    truncated = True
                    break
                if res.reachable:
                    solutions.append(relaxed)
                    out.witnesses.append(Witness(tuple(sorted(relaxed)), res.actions or [],
                                                 res.violations))
                    continue
                blocker = search.shrink(res.enforced)
                if blocker not in search.cores:
                    search.cores.append(blocker)
            if len(relaxed) >= max_size:
                truncated = True
                continue
            for c in sorted(blocker):
                cand = relaxed | {c}
                if cand not in seen:
                    seen.add(cand)
                    nxt.append(cand)
        if truncated and search.checks >= search.max_checks:
            break
        frontier = sorted(nxt, key=lambda s: (len(s), sorted(s)))
    out.blocking = sorted((sorted(s) for s in solutions), key=lambda s: (len(s), s))
    out.witnesses.sort(key=lambda w: (len(w.relaxed), w.relaxed))
    out.cores = search.cores
    out.truncated = truncated
    out.checks = search.checks
    return out
