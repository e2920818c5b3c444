"""What `macoplanner fuzz` checks on each plan, and how a failing plan is made minimal.

* differential: the optimized verifier and the reference verifier give the same outcome —
  the same verdict and the same set of (kind, rule, step) violations, or both refuse the plan
  as input, or both find the action model unexecutable;
* extension: a violation of a prefix-closed check (precondition, safety, parameter, verify,
  FSM, or an LTLf rule whose prefix is doomed before the terminal position) is still reported
  at the same step when steps are appended;
* minimality: the plan cut just before such a violation's step does not report it (for an
  LTLf rule: not at an earlier step — the cut plan's own terminal position may legitimately
  violate an invariant there);
* renaming: writing the plan's quantities in other units (300 s as 5 min, 25 Hz as 0.025 kHz)
  changes nothing. Only renamings that round-trip exactly through both verifiers' unit
  conversions are used, so that float rounding is never mistaken for a bug;
* detent: writing each step that names a position of a control with declared angles as the
  rotate by that position's detent angle (`fuzz_gen.angle_forms`, form 0) is the same act:
  the same verdict and the same (kind, rule, step) violations, whatever the step's text.

Each failure has a `key`: the check and what went wrong, without step numbers. The fuzz run
(`fuzz_run`) shrinks a failing plan with hypothesis while the same key still fails, so that
a minimal plan shows the same fault as the plan it came from.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from macoplanner.ir_schema import units as U

if TYPE_CHECKING:
    from macoplanner.checker.reference import RefResult
    from macoplanner.compiler.semantics.compiled import CompiledDevice
    from macoplanner.ir_schema.model import Device

PREFIX_CLOSED = frozenset({"precondition", "safety", "parameter", "verify", "fsm"})
RENAMES = ("s", "min", "h", "ms", "Hz", "kHz", "mHz", "rpm", "mW", "W", "kW", "degC", "K",
           "degF", "deg", "rad", "V", "mV", "kV", "%", "bar", "kPa", "mm", "cm", "m", "A",
           "mA")
Plan = dict[str, Any]
#: The most completions of facts left unknown that one plan's check judges.
MAX_COMPLETIONS = 64


@dataclass(frozen=True)
class Outcome:
    """What one verifier made of a plan."""

    kind: str  # result | input | spec | crash
    verdict: str | None = None
    triples: frozenset[tuple[str, str, int]] = frozenset()
    message: str = ""
    facts: tuple[str, ...] = ()  # unknown: the facts left unknown that completions may give

    def signature(self) -> tuple[Any, ...]:
        if self.kind == "result":
            return (self.verdict, self.triples)
        return (self.kind,)

    def to_json(self) -> dict[str, Any]:
        return {"outcome": self.kind, "verdict": self.verdict,
                "violations": [{"kind": k, "rule": r, "step": s}
                               for k, r, s in sorted(self.triples, key=lambda t: (t[2], t))],
                "message": self.message}


@dataclass
class Failure:
    check: str  # differential | extension | minimality | renaming | detent
    message: str
    plan: Plan
    key: tuple[Any, ...]  # the check and the fault, steps left out: what shrinking keeps
    details: dict[str, Any] = field(default_factory=dict)


def fault(a: Outcome, b: Outcome) -> tuple[Any, ...]:
    """How two outcomes differ, step numbers left out (a shrunk plan moves the steps)."""
    if a.kind != "result" or b.kind != "result":
        return (a.kind, a.message.partition(":")[0] if a.kind == "crash" else "",
                b.kind, b.message.partition(":")[0] if b.kind == "crash" else "")
    pa = {t[:2] for t in a.triples}
    pb = {t[:2] for t in b.triples}
    return (a.verdict, b.verdict, tuple(sorted(pa - pb)), tuple(sorted(pb - pa)))


def _disagree(opt: Outcome, ref: Outcome) -> bool:
    """A failure of the differential check: different outcomes, or a crash on either side
    (two verifiers crashing alike is still a bug, not an agreement)."""
    if ref.kind == "unknown":  # outside the reference's reading: counted, not compared
        return opt.kind == "crash"
    return opt.kind == "crash" or ref.kind == "crash" or opt.signature() != ref.signature()

class Checks:
    """Both verifiers of one device and the checks that compare them."""

    def __init__(self, device: Device, cd: CompiledDevice) -> None:
        from macoplanner.checker.reference import ReferenceVerifier
        from macoplanner.checker.verify import Verifier
        from macoplanner.grammar.parser import parse_condition

        self.cd = cd
        self.opt = Verifier(cd)
        self.ref = ReferenceVerifier(device, parse_condition)
        self.unread = 0  # plans the reference cannot read: a start value left unknown

    # -------------------------------------------------------------- running

    def optimized(self, plan: Plan) -> Outcome:
        from macoplanner.compiler.semantics.plans import InputError
        from macoplanner.compiler.semantics.rollout import SpecModelError

        try:
            r = self.opt.run(plan)
        except InputError as e:
            return Outcome("input", message=str(e))
        except SpecModelError as e:
            return Outcome("spec", message=str(e))
        except Exception as e:  # a crash of the verifier is a finding, not a fuzzer error
            return Outcome("crash", message=f"{type(e).__name__}: {e}")
        return Outcome("result", r.verdict, frozenset((f.kind, f.rule, f.step)
                                                      for f in r.findings))

    def reference(self, plan: Plan) -> tuple[Outcome, RefResult | None]:
        from macoplanner.checker.reference import RefInputError, RefSpecError, Unknown

        try:
            r = self.ref.run(plan)
        except Unknown as e:
            self.unread += 1
            return Outcome("unknown", message=str(e), facts=e.facts), None
        except RefInputError as e:
            return Outcome("input", message=str(e)), None
        except RefSpecError as e:
            return Outcome("spec", message=str(e)), None
        except Exception as e:
            return Outcome("crash", message=f"reference: {type(e).__name__}: {e}"), None
        return Outcome("result", r.verdict, r.triples()), r

    def completions(self, plan: Plan, opt: Outcome, ref: Outcome) -> Failure | None:
        """The checker accepted a plan that leaves facts unknown: it must hold whatever they
        are, so the reference must accept it with every value of theirs given (up to
        `MAX_COMPLETIONS` of them; numbers, and facts an observation left open, are not
        enumerated)."""
        import itertools

        pools = []
        for f in ref.facts:
            info = self.ref.m.vars[f]
            if info.type == "number":
                return None
            pools.append([False, True] if info.type == "bool" else list(info.values))
        unread = self.unread  # a completion left open by an observation is no new plan
        for values in itertools.islice(itertools.product(*pools), MAX_COMPLETIONS):
            given = dict(zip(ref.facts, values, strict=True))
            got, _ = self.reference({**plan, "initial_state": {**plan["initial_state"],
                                                               **given}})
            self.unread = unread
            if got.kind == "result" and got.verdict != "accepted":
                what = ", ".join(f"{k} = {str(v).lower()}" for k, v in given.items())
                return Failure("differential", f"optimized accepted with {', '.join(ref.facts)} "
                               f"unknown; reference rejected with {what}", plan,
                               ("differential", "accepted", "completion",
                                tuple(sorted({t[:2] for t in got.triples}))),
                               {"optimized": opt.to_json(), "reference": got.to_json(),
                                "completion": given})
        return None

    # -------------------------------------------------------------- the checks

    def differential(self, plan: Plan
                     ) -> tuple[Failure | None, Outcome, RefResult | None]:
        opt = self.optimized(plan)
        ref, detail = self.reference(plan)
        if ref.kind == "unknown" and opt.verdict == "accepted":
            return self.completions(plan, opt, ref), opt, detail
        if not _disagree(opt, ref):
            return None, opt, detail
        return Failure("differential", difference(opt, ref), plan,
                       ("differential", *fault(opt, ref)),
                       {"optimized": opt.to_json(), "reference": ref.to_json()}), opt, detail

    def closed(self, plan: Plan, opt: Outcome, detail: RefResult | None) -> list[tuple[str, str, int]]:
        """The violations of `opt` that no extension of the plan can undo."""
        n = len(plan["steps"])
        out = []
        for kind, rule, step in opt.triples:
            if kind in PREFIX_CLOSED:
                out.append((kind, rule, step))
            elif kind == "ltl" and detail is not None and rule in detail.ltl:
                pos, dead = detail.ltl[rule]
                if dead and pos < n:
                    out.append((kind, rule, step))
        return sorted(out, key=lambda t: (t[2], t))

    def extension(self, plan: Plan, opt: Outcome, detail: RefResult | None,
                  tail: list[dict[str, Any]]) -> Failure | None:
        closed = self.closed(plan, opt, detail)
        if not closed or not tail:
            return None
        longer = _extend(plan, tail)
        got = self.optimized(longer)
        missing = [v for v in closed if v not in got.triples]
        if not missing:
            return None
        kind, rule, _ = missing[0]
        return Failure("extension", f"{kind} {rule} at step {missing[0][2]} is no longer "
                       f"reported once {len(tail)} step(s) are appended", plan,
                       ("extension", kind, rule),
                       {"appended": tail, "optimized": opt.to_json(),
                        "extended": got.to_json()})

    def minimality(self, plan: Plan, opt: Outcome, detail: RefResult | None) -> Failure | None:
        for kind, rule, step in self.closed(plan, opt, detail):
            bad = self._earlier(plan, kind, rule, step)
            if bad is None:
                continue
            return Failure("minimality", f"{kind} {rule} is reported at step {step}, but the "
                           f"plan cut before that step already reports it at step {bad}",
                           plan, ("minimality", kind, rule), {"optimized": opt.to_json()})
        return None

    def _earlier(self, plan: Plan, kind: str, rule: str, step: int) -> int | None:
        cut = copy.deepcopy(plan)
        cut["steps"] = cut["steps"][:step - 1]
        got = self.optimized(cut)
        for k, r, s in got.triples:
            if (k, r) == (kind, rule) and (kind != "ltl" or s < step - 1):
                return s
        return None

    def renaming(self, plan: Plan, opt: Outcome) -> Failure | None | bool:
        """A failure, None (renaming changed nothing), or False (nothing to rename)."""
        return self._same_outcome("renaming", rename(plan, self.cd), plan, opt, "renamed",
                                  "writing the plan's quantities in other units")

    def detent(self, plan: Plan, opt: Outcome) -> Failure | None | bool:
        """A failure, None (the detent angles changed nothing), or False (no step to write
        as an angle)."""
        return self._same_outcome("detent", at_detents(plan, self.cd), plan, opt, "turned",
                                  "writing the positions as their detent angles")

    def _same_outcome(self, check: str, rewritten: Plan | None, plan: Plan, opt: Outcome,
                      label: str, what: str) -> Failure | None | bool:
        """A metamorphic check: the rewritten plan must get the same verdict and violations
        (False when the rewriting had nothing to change)."""
        if rewritten is None:
            return False
        got = self.optimized(rewritten)
        if got.signature() == opt.signature():
            return None
        return Failure(check, f"{what} changes the outcome: {difference(opt, got)}", plan,
                       (check, *fault(opt, got)),
                       {f"{label}_plan": rewritten, "optimized": opt.to_json(),
                        label: got.to_json()})


def at_detents(plan: Plan, cd: CompiledDevice) -> Plan | None:
    """The plan with every step naming a position of a control with angles written as the
    rotate by its detent angle (None: no such step)."""
    from macoplanner.checker.fuzz_gen import angle_forms

    out = copy.deepcopy(plan)
    changed = False
    for i, step in enumerate(out["steps"]):
        forms = angle_forms(cd, step) if isinstance(step, dict) and "action" in step else []
        if forms:
            out["steps"][i] = forms[0]
            changed = True
    return out if changed else None


def _extend(plan: Plan, tail: list[dict[str, Any]]) -> Plan:
    out = copy.deepcopy(plan)
    out["steps"] = out["steps"] + copy.deepcopy(tail)
    return out


def difference(a: Outcome, b: Outcome) -> str:
    if a.kind != "result" or b.kind != "result":
        return f"optimized: {a.kind} {a.message}".rstrip() + "; reference: " + \
            f"{b.kind} {b.message}".rstrip()
    only_a = sorted(a.triples - b.triples)
    only_b = sorted(b.triples - a.triples)
    parts = [f"optimized {a.verdict}, reference {b.verdict}"] if a.verdict != b.verdict else []
    if only_a:
        parts.append("only the optimized verifier reports " + ", ".join(
            f"{k} {r} at {s}" for k, r, s in only_a))
    if only_b:
        parts.append("only the reference reports " + ", ".join(
            f"{k} {r} at {s}" for k, r, s in only_b))
    return "; ".join(parts) or "the outcomes differ"


# ------------------------------------------------------------------ unit renaming


def rename(plan: Plan, cd: CompiledDevice) -> Plan | None:
    """The plan with every renamable quantity written in another unit (None: nothing to
    rename). Deterministic: the first unit of `RENAMES` that round-trips exactly."""
    out = copy.deepcopy(plan)
    changed = False
    slots = {s.name: s for s in cd.symbols.slots}
    for k, v in list(out["initial_state"].items()):
        info = slots.get(k)
        if info is None or info.type != "number" or info.unit is None:
            continue
        num = _parse_number(v)
        if num is None:
            continue
        value = num[0] if num[1] is None else cd.units.convert(num[0], num[1], info.unit)
        alt = _alternative(value, info.unit, info.unit, cd, skip=num[1])
        if alt is not None:
            out["initial_state"][k] = f"{_fmt(alt[0])} {alt[1]}"
            changed = True
    for step in out["steps"]:
        if step.get("action") != "rotate" or not isinstance(step.get("value"), float | int) \
                or isinstance(step.get("value"), bool) or step.get("unit") is None:
            continue
        c = cd.symbols.controls.get(step.get("target"))
        if c is None:
            continue
        target = c.value_unit(cd.symbols.slots)
        if target is None:
            continue
        value = cd.units.convert(float(step["value"]), step["unit"], target)
        alt = _alternative(value, target, target, cd, skip=step["unit"])
        if alt is not None:
            step["value"], step["unit"] = alt
            changed = True
    return out if changed else None


def _alternative(value: float, unit: str, target: str, cd: CompiledDevice, skip: str | None
                 ) -> tuple[float, str] | None:
    for alt in RENAMES:
        if alt in (unit, skip) or not U.is_unit(alt) or not U.same_dimension(alt, unit):
            continue
        try:
            v2 = U.convert(value, unit, alt)
            if U.convert(v2, alt, target) != value or cd.units.convert(v2, alt, target) != value:
                continue
        except (ValueError, U.UnitError):
            continue
        if repr(v2) == _fmt(v2) or float(_fmt(v2)) == v2:
            return v2, alt
    return None


def _fmt(v: float) -> str:
    return repr(float(v)) if not float(v).is_integer() else str(int(v))


def _parse_number(v: Any) -> tuple[float, str | None] | None:
    if isinstance(v, bool):
        return None
    if isinstance(v, int | float):
        return float(v), None
    if isinstance(v, str):
        parts = v.split()
        if 1 <= len(parts) <= 2:
            try:
                return float(parts[0]), parts[1] if len(parts) == 2 else None
            except ValueError:
                return None
    return None
