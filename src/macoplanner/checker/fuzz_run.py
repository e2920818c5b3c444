"""One device's `macoplanner fuzz` run, driven by hypothesis.

The first pass only generates: exactly N seeded draws of `fuzz_strategies.cases` are checked
(`fuzz_check`) and tallied, nothing is raised, so the counts are those of N plans, and the
failure keys met are noted. Then each key (up to `MAX_KEPT` per check; the rest of a check
share one more) gets a search of its own with shrinking on, in which only that key raises:
hypothesis finds it again on the same seeded path, shrinks it (its shrink budget is per search,
so one fault never starves another), and runs the minimal plan last, which is therefore the
last plan seen.

Determinism: hypothesis is seeded from `--seed` and the device's name, with no example
database, so the same command with the same seed gives the same plans.
"""

from __future__ import annotations

import contextlib
import hashlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from macoplanner.checker.fuzz_check import Checks, Failure, Plan
from macoplanner.checker.fuzz_gen import PlanSpace, Step
from macoplanner.checker.fuzz_strategies import MUTATIONS, Case, cases

if TYPE_CHECKING:
    from hypothesis.strategies import SearchStrategy

    from macoplanner.compiler.semantics.compiled import CompiledDevice
    from macoplanner.ir_schema.model import Device

#: Distinct faults shrunk and written per device and check; further faults of that check
#: share one more file (a badly broken verifier fails in many ways, and each shrink costs
#: hundreds of checks).
MAX_KEPT = 25
CHECKS = ("differential", "extension", "minimality", "renaming", "detent")


class Found(Exception):
    """The failure a shrinking search is after, raised for hypothesis to shrink."""


def hypothesis_seed(seed: int, device: str) -> int:
    return int.from_bytes(hashlib.sha256(f"{seed}:{device}".encode()).digest()[:8], "big")


def explore(strategy: SearchStrategy[Any], examples: int, seed: int,
            body: Callable[[Any], None], shrink: bool = False) -> None:
    """Run `body` on `examples` draws of `strategy` (seeded); with `shrink`, the first draw on
    which `body` raises is shrunk by hypothesis and the exception re-raised."""
    from hypothesis import HealthCheck, Phase, Verbosity, given, settings
    from hypothesis import seed as seeded

    if examples <= 0:
        return

    @seeded(seed)
    @settings(max_examples=examples, database=None, deadline=None, derandomize=False,
              phases=(Phase.generate, Phase.shrink) if shrink else (Phase.generate,),
              report_multiple_bugs=False, suppress_health_check=list(HealthCheck),
              verbosity=Verbosity.quiet, print_blob=False)
    @given(strategy)
    def run(case: Any) -> None:
        body(case)

    run()


@dataclass
class Tally:
    """What the first pass counts: verdicts, checks run and checks failed, and the plans each
    mutation changed."""

    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(
        ("plans", "accepted", "rejected", "input", "spec", "unknown"), 0))
    ran: dict[str, int] = field(default_factory=lambda: dict.fromkeys(CHECKS, 0))
    failed: dict[str, int] = field(default_factory=lambda: dict.fromkeys(CHECKS, 0))
    mutations: dict[str, int] = field(default_factory=lambda: dict.fromkeys(MUTATIONS, 0))


def examine(checks: Checks, case: Case, tally: Tally | None = None) -> list[Failure]:
    """Every check on one case; counted in `tally` when given."""
    plan, tail, mutated = case
    t = tally or Tally()
    t.counts["plans"] += 1
    for m in mutated:
        t.mutations[m] += 1
    found: list[Failure | None] = []
    fail, opt, detail = checks.differential(plan)
    t.ran["differential"] += 1
    if fail is not None:
        found.append(fail)
    else:
        key = opt.verdict if opt.kind == "result" else opt.kind
        t.counts[key or "input"] += 1
        if opt.kind == "result":
            renamed = checks.renaming(plan, opt)
            if renamed is not False:
                t.ran["renaming"] += 1
                found.append(renamed)
            turned = checks.detent(plan, opt)
            if turned is not False:
                t.ran["detent"] += 1
                found.append(turned)
            if opt.verdict == "rejected":
                t.ran["extension"] += 1
                t.ran["minimality"] += 1
                found.append(checks.extension(plan, opt, detail, tail))
                found.append(checks.minimality(plan, opt, detail))
    out = [f for f in found if isinstance(f, Failure)]
    for f in out:
        t.failed[f.check] += 1
    return out


def _size(plan: Plan) -> tuple[int, int, str]:
    return len(plan["steps"]), len(plan["initial_state"]), repr(plan)


class _Shrinking:
    """A search after one fault: raises on it alone, remembers the first plan that showed it
    and the smallest (hypothesis's last example is its shrink result, but a search whose
    shrinking is cut short can end on a larger one than it met before)."""

    def __init__(self, checks: Checks, wanted: Callable[[Failure], bool]) -> None:
        self.checks = checks
        self.wanted = wanted
        self.first: Plan | None = None
        self.last: Failure | None = None
        self.tail: list[Step] = []

    def __call__(self, case: Case) -> None:
        f = next((f for f in examine(self.checks, case) if self.wanted(f)), None)
        if f is None:
            return
        if self.first is None:
            self.first = f.plan
        if self.last is None or _size(f.plan) <= _size(self.last.plan):
            self.last, self.tail = f, case[1]
        raise Found(f.message)

    def _polish(self, f: Failure) -> Failure:
        """Hypothesis shrinks well but stops short of a local minimum now and then: leave out
        one step or start-state entry at a time while the same fault remains."""
        while True:
            plan = f.plan
            smaller = [{**plan, "steps": plan["steps"][:i] + plan["steps"][i + 1:]}
                       for i in range(len(plan["steps"]))]
            smaller += [{**plan, "initial_state": {k: v for k, v in plan["initial_state"].items()
                                                   if k != name}}
                        for name in plan["initial_state"]]
            found = next((g for s in smaller for g in examine(self.checks, (s, self.tail, ()))
                          if self.wanted(g)), None)
            if found is None:
                return f
            f = found

    def kept(self) -> dict[str, Any] | None:
        if self.last is None or self.first is None:
            return None
        f = self._polish(self.last)
        return {"check": f.check, "message": f.message, "plan": f.plan,
                "original_plan": self.first, "details": f.details}


def targets(keys: list[tuple[Any, ...]]) -> list[Callable[[Failure], bool]]:
    """One predicate per fault to shrink: the first `MAX_KEPT` keys of each check, then one
    for all the later keys of a check."""
    out: list[Callable[[Failure], bool]] = []
    for check in CHECKS:
        mine = [k for k in keys if k[0] == check]
        out += [lambda f, k=k: f.key == k for k in mine[:MAX_KEPT]]
        if len(mine) > MAX_KEPT:
            rest = frozenset(mine[MAX_KEPT:])
            out.append(lambda f, rest=rest: f.key in rest)
    return out


def fuzz_device(device: Device, cd: CompiledDevice, examples: int, seed: int
                ) -> dict[str, Any]:
    """Fuzz one device; returns its report (minimal failing plans in `kept`)."""
    space = PlanSpace(device, cd)
    checks = Checks(device, cd)
    strategy = cases(space)
    hseed = hypothesis_seed(seed, device.name)
    tally = Tally()
    keys: dict[tuple[Any, ...], None] = {}

    def count(case: Case) -> None:
        keys.update((f.key, None) for f in examine(checks, case, tally))

    explore(strategy, examples, hseed, count)
    tally.counts["unknown"] = checks.unread  # outside the reference; also in the counts above
    kept: list[dict[str, Any]] = []
    for wanted in targets(list(keys)):
        search = _Shrinking(checks, wanted)
        with contextlib.suppress(Found):
            explore(strategy, examples, hseed, search, shrink=True)
        k = search.kept()
        if k is not None and not any(x["check"] == k["check"] and x["plan"] == k["plan"]
                                     for x in kept):
            kept.append(k)  # the same minimal plan again: one file is enough
    return {"device": device.name, **tally.counts, "checks": tally.ran,
            "failed": tally.failed, "failures": sum(tally.failed.values()),
            "mutations": tally.mutations, "kept": kept}
