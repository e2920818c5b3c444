"""The runtime form of a compiled device: generated functions bound, per-action plans cached.

`LinkedDevice.view(three_valued)` gives the evaluators the rollout uses, both generated from
the one definition in `conditions`: two-valued functions (compiled with the device) when every
value is known, three-valued (Kleene) ones, generated on first use, when Abs() left some value
unknown. Everything that depends only on the action (which action rules,
safety clauses and FSM triggers it matches, its built-in setting effect, its action atoms) is
computed once per distinct action and cached in a `StepPlan`.
"""

from __future__ import annotations

import marshal
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.compiled import (
    ActionRuleC,
    AutoC,
    CompiledDevice,
    EffC,
    FsmC,
    LimitC,
    ReqC,
    SafetyC,
    TransC,
)
from macoplanner.compiler.semantics.patterns import Action, match_bits
from macoplanner.compiler.semantics.rules import RuleC
from macoplanner.compiler.semantics.values import UNKNOWN

CondFn = C.CondFn
Guarded = tuple[CondFn | None, TransC]


@dataclass(slots=True)
class StepPlan:
    """What one distinct action does and triggers, independent of the state."""

    action: Action
    text: str
    A: tuple[Any, ...]
    requires: tuple[tuple[CondFn, ReqC, ActionRuleC], ...]
    safety: tuple[tuple[CondFn, SafetyC], ...]
    builtin: tuple[int, Any] | None
    builtin_written: frozenset[int]
    effects: tuple[tuple[int, str, CondFn, CondFn | None, EffC], ...]
    fx: Callable[..., list[Any]] | None  # generated effects (fast view), see effectcode
    fsm: tuple[dict[tuple[int, int], list[Guarded]], ...]
    verify: CondFn | None
    verify_cond: C.LCond | None
    # an angle at no position of a positional control: (rule, what is wrong), a violation
    # that stops the rollout, since what the device does then is not modelled
    fault: tuple[str, str] | None = None


class RuleRuntime:
    """One rule's DFA as integers: the compiled table, or (for rules with many atoms) a table
    filled lazily from the LTLf engine's DFA."""

    def __init__(self, rule: RuleC) -> None:
        self.rule = rule
        self.table = rule.table
        self.accepting = set(rule.accepting)
        self.dead = set(rule.dead)
        self._dfa: Any = None
        self._ids: dict[Any, int] = {}
        self._order: list[Any] = []
        self._rows: list[dict[int, int]] = []
        if self.table is None:
            self._start_lazy()

    def _start_lazy(self) -> None:
        from macoplanner.compiler import ltlf

        assert self.rule.tree is not None  # kept by the compiler exactly for lazy rules
        self._dfa = ltlf.compile_dfa(self.rule.tree)
        self._atoms = sorted(self._dfa.atoms)
        self._intern(self._dfa.initial)

    def _intern(self, q: Any) -> int:
        i = self._ids.get(q)
        if i is None:
            i = self._ids[q] = len(self._order)
            self._order.append(q)
            self._rows.append({})
            if q in self._dfa.accepting:
                self.accepting.add(i)
            if self._dfa.is_dead(q):
                self.dead.add(i)
        return i

    def step(self, q: int, local: int) -> int:
        if self.table is not None:
            return self.table[q][local]
        row = self._rows[q]
        nq = row.get(local)
        if nq is None:
            letter = frozenset(a for b, a in enumerate(self._atoms) if (local >> b) & 1)
            nq = row[local] = self._intern(self._dfa.step(self._order[q], letter))
        return nq


class Product:
    """All rules of a device run in lock step: product states are interned to integers and
    the transition on a (global) letter is cached, so a step costs one dict lookup."""

    def __init__(self, rules: list[RuleRuntime]) -> None:
        self.rules = rules
        self.extract = [[(1 << g, 1 << b) for b, g in enumerate(r.rule.atoms)] for r in rules]
        init = tuple(r.rule.initial for r in rules)
        self.tuples: list[tuple[int, ...]] = []
        self.dead: list[int] = []
        self.accept: list[int] = []
        self.next: list[dict[int, int]] = []
        self._index: dict[tuple[int, ...], int] = {}
        self._intern(init)

    def _intern(self, t: tuple[int, ...]) -> int:
        i = self._index.get(t)
        if i is None:
            i = self._index[t] = len(self.tuples)
            self.tuples.append(t)
            dead = acc = 0
            for k, (r, q) in enumerate(zip(self.rules, t, strict=True)):
                if q in r.dead:
                    dead |= 1 << k
                if q in r.accepting:
                    acc |= 1 << k
            self.dead.append(dead)
            self.accept.append(acc)
            self.next.append({})
        return i

    def local(self, k: int, letter: int) -> int:
        out = 0
        for g, b in self.extract[k]:
            if letter & g:
                out |= b
        return out

    def step(self, pid: int, letter: int) -> int:
        nxt = self.next[pid].get(letter)
        if nxt is None:
            t = self.tuples[pid]
            nt = tuple(r.step(q, self.local(k, letter))
                       for k, (r, q) in enumerate(zip(self.rules, t, strict=True)))
            nxt = self.next[pid][letter] = self._intern(nt)
        return nxt


class View:
    """The evaluators of one logic (two-valued fast, or three-valued) and their plan cache."""

    def __init__(self, linked: LinkedDevice, three_valued: bool) -> None:
        self.linked = linked
        self.three_valued = three_valued
        cd = linked.cd
        if three_valued:
            self.cond, self.value = C.compile_functions(cd.conds, cd.values, True)
            self.label: Callable[..., Any] = self._label3
            self.modes = [self._mode3(f) for f in cd.fsms]
        else:
            ns = linked.namespace
            self.cond = [ns[f"c{i}"] for i in range(len(cd.conds))]
            self.value = [ns[f"v{i}"] for i in range(len(cd.values))]
            self.label = ns["label"]
            self.modes = [ns[f"mode{j}"] for j in range(len(cd.fsms))]
            self.first_auto: Callable[[list[Any], int], int] = ns["first_auto"]
            self.auto_fx: list[Any] = [ns.get(f"ax{i}") for i in range(len(cd.autos))]
        self.autos: tuple[tuple[CondFn, tuple[Any, ...], AutoC], ...] = tuple(
            (self.cond[a.when], self._effects(a.effects), a) for a in cd.autos)
        self.fsm_auto: tuple[dict[tuple[int, int], list[Guarded]], ...] = tuple(
            self._table(f.transitions, None) for f in cd.fsms)
        self.limits: dict[int, list[LimitC]] = {}
        for lim in cd.limits:
            self.limits.setdefault(lim.slot, []).append(lim)
        # the values every limit of a slot allows (fast path: one comparison per write)
        self.envelope = {slot: (max(x.lo for x in lims), min(x.hi for x in lims))
                         for slot, lims in self.limits.items()}
        self.plans: dict[Action, StepPlan] = {}

    def _label3(self, s: list[Any], A: tuple[Any, ...]) -> tuple[int, int]:
        """The letter of a position in three-valued logic: (true atoms, unknown atoms)."""
        bits = unknown = 0
        for k, a in enumerate(self.linked.cd.atoms):
            if a.kind == "action":
                v: bool | None = (A[0] >> a.cond) & 1 == 1
            else:
                v = self.cond[a.cond](s, A)
            if v is None:
                unknown |= 1 << k
            elif v:
                bits |= 1 << k
        return bits, unknown

    def _mode3(self, f: FsmC) -> Callable[[list[Any], tuple[Any, ...]], int | None]:
        """The mode of a state in three-valued logic: an index, -1 (no mode), -2 (several),
        or None when unknown values leave it open (`fsm.replay` then completes them)."""
        conds = [self.cond[i] for i in f.mode_conds]

        def mode(s: list[Any], A: tuple[Any, ...]) -> int | None:
            values = [c(s, A) for c in conds]
            true = [k for k, v in enumerate(values) if v is True]
            if len(true) > 1:
                return -2
            if true:
                return true[0]
            return None if any(v is None for v in values) else -1

        return mode

    def _effects(self, effects: tuple[EffC, ...]) -> tuple[Any, ...]:
        return tuple((e.slot, e.op, self.value[e.vfn],
                      self.cond[e.when] if e.when is not None else None, e) for e in effects)

    def _table(self, transitions: tuple[TransC, ...],
               bits: int | None) -> dict[tuple[int, int], list[Guarded]]:
        """FSM transitions triggered by an action with pattern `bits` (None: the autos)."""
        out: dict[tuple[int, int], list[Guarded]] = {}
        for t in transitions:
            if bits is None:
                if t.trigger is not None:
                    continue
            elif t.trigger is None or not (bits >> t.trigger) & 1:
                continue
            guard = self.cond[t.guard] if t.guard is not None else None
            for src in t.sources:
                out.setdefault((src, t.target), []).append((guard, t))
        return out

    def plan(self, a: Action) -> StepPlan:
        p = self.plans.get(a)
        if p is None:
            p = self.plans[a] = self._build(a)
        return p

    def _build(self, a: Action) -> StepPlan:
        cd = self.linked.cd
        sym = cd.symbols
        bits = match_bits(cd.patterns, a, sym, cd.units)
        rules = [r for r in cd.actions if (bits >> r.pattern) & 1]
        requires = tuple((self.cond[q.cond], q, r) for r in rules for q in r.requires)
        safety = tuple((self.cond[k.trigger], k) for k in cd.safety if bits & k.forbid)
        builtin = fault = None
        if a.primitive in ("toggle", "rotate") and a.target in sym.controls:
            control = sym.controls[a.target]
            slot = control.slot
            if isinstance(a.value, float):
                fault = control.angle_fault(a.value)
            # the setting changes to a position, or to a number for a numeric setting; an
            # angle at no position of a positional control is no setting (it is a fault)
            if slot is not None and (isinstance(a.value, str)
                                     == (sym.slots[slot].type == "enum")):
                builtin = (slot, a.value)
        effects = tuple(x for r in rules for x in self._effects(r.effects))
        fsm = tuple(self._table(f.transitions, bits) for f in cd.fsms)
        verify = vcond = None
        if a.primitive == "verify":
            vcond = self.linked.verify_conds[a.condition or ""]
            verify = self.linked.condition(vcond, self.three_valued)
        written = frozenset((builtin[0],)) if builtin is not None else frozenset()
        fx = None
        if effects and not self.three_valued:
            from macoplanner.compiler.semantics.effectcode import compile_effects

            fx = compile_effects([(e.slot, e.op, e.value,
                                   cd.conds[e.when] if e.when is not None else None)
                                  for r in rules for e in r.effects], frozenset(self.limits))
        return StepPlan(a, a.text(sym), (bits, a.value, a.seconds), requires, safety, builtin,
                        written, effects, fx, fsm, verify, vcond, fault)


class LinkedDevice:
    """A compiled device with its generated code loaded; one per process and device."""

    def __init__(self, cd: CompiledDevice) -> None:
        self.cd = cd
        self.namespace: dict[str, Any] = {"__builtins__": {"float": float}}
        exec(marshal.loads(cd.code), self.namespace)  # generated by compiled.generate
        self.verify_conds: dict[str, C.LCond] = {}
        self._conditions: dict[tuple[C.LCond, bool], CondFn] = {}
        self._views: dict[bool, View] = {}
        self._product: Product | None = None
        self._rules: list[RuleRuntime] | None = None
        self.cond_deps = [C.deps(c) for c in cd.conds]

    def view(self, three_valued: bool) -> View:
        v = self._views.get(three_valued)
        if v is None:
            v = self._views[three_valued] = View(self, three_valued)
        return v

    @property
    def rules(self) -> list[RuleRuntime]:
        if self._rules is None:
            self._rules = [RuleRuntime(r) for r in self.cd.rules]
        return self._rules

    @property
    def product(self) -> Product:
        if self._product is None:
            self._product = Product(self.rules)
        return self._product

    def condition(self, c: C.LCond, three_valued: bool) -> CondFn:
        """A condition met at check time (a plan's `verify`), generated once per logic."""
        fn = self._conditions.get((c, three_valued))
        if fn is None:
            fn = self._conditions[(c, three_valued)] = C.compile_function(c, three_valued)
        return fn


__all__ = ["UNKNOWN", "LinkedDevice", "StepPlan", "View"]
