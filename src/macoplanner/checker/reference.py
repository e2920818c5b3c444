"""The reference verifier: a direct, deliberately plain reading of docs/spec-language.md.

`macoplanner fuzz` compares it with the optimized verifier (`checker.verify`), which compiles
conditions into generated code, tabulates DFAs, caches per-action plans and shares states
between steps. This one shares nothing with that path but the IR (rules come typed from it;
the only text it meets, a plan's `verify` condition, is parsed by the parser it is given, the
one that builds the IR, and the plan.json schema): conditions, patterns
and units are evaluated by `reference_eval` over the expression trees; LTLf rules by the
textbook evaluator `compiler.ltlf.reference.holds` plus formula progression
(`reference_ltl`); the Safety FSM by replaying every micro-state against the transition
table. Where docs/spec-language.md leaves a choice open, docs/checker.md decides (rule ids,
step numbers of an empty plan, what an FSM's modes are, an angle turned on a positional
control).

One step u in state x (the rollout f̂):

1. every action rule whose pattern matches u applies; a false `requires` (in x) is a
   `precondition` violation; a safety clause whose trigger holds in x and that forbids a
   pattern u matches is a `safety` violation; `verify(c)` with c false in x is a `verify`
   violation; the value toggle/rotate writes must respect the limits of its variable;
2. a failing precondition stops the rollout after this step (nothing later is modelled);
3. otherwise the built-in setting is written, then every `set` of the matching rules,
   evaluated on x, is applied at once (`+=` adds to the value in x); each number written must
   respect its variable's range, its knob's range and the parameters `for` it (with
   tolerance): a `parameter` violation otherwise;
4. then the first `auto` (spec order) whose `when` holds and whose effects change the state
   applies, repeatedly, to a fixpoint.

Every violation is reported once per (kind, rule), at its earliest step. The trace for the
rules is σ = ⟨L(x0,u1), …, L(x_{N-1},u_N), L_T(x_N)⟩ (no terminal letter when the rollout
stopped); a rule is violated at the earliest doomed prefix, or at step N for an eventuality
still open at the end.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from macoplanner.checker.reference_eval import Act, Model, RefError, State, convert
from macoplanner.checker.reference_ltl import RuleLtl
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import ltlf
from macoplanner.ir_schema import model as M

MAX_AUTO_FIRINGS = 100


class RefInputError(Exception):
    """The plan cannot be used (unknown names, values that do not fit)."""


class RefSpecError(Exception):
    """The action model cannot be executed (two values for one variable, an auto cycle)."""


@dataclass
class RefResult:
    violations: dict[tuple[str, str], int] = field(default_factory=dict)
    stopped: int | None = None
    ltl: dict[str, tuple[int, bool]] = field(default_factory=dict)  # rule -> (position, dead)
    states: list[State] = field(default_factory=list)  # x0 .. x_N (x0 .. x_{k-1} if stopped)
    length: int = 0

    @property
    def accepted(self) -> bool:
        return not self.violations and self.stopped is None

    @property
    def verdict(self) -> str:
        return "accepted" if self.accepted else "rejected"

    def triples(self) -> frozenset[tuple[str, str, int]]:
        return frozenset((k, r, s) for (k, r), s in self.violations.items())

    def add(self, kind: str, rule: str, step: int) -> None:
        self.violations.setdefault((kind, rule), step)


class ReferenceVerifier:
    """One device; `run(plan)` verifies a plan document (a dict or `ir_schema.plan.Plan`).

    `parse_condition` reads a plan's `verify` text (it raises on text that is no condition).
    """

    def __init__(self, device: M.Device, parse_condition: Callable[[str], X.Expr]) -> None:
        self.device = device
        self.parse = parse_condition
        self.m = Model(device)
        self.rules = [(r, RuleLtl(r.formula)) for r in device.rules]
        self.atoms: dict[str, Any] = {}
        for r in device.rules:
            self.atoms.update(ltlf.atom_exprs(r.formula))
        self.limits = self._limits()
        self.fsm_modes = {f.name: _fsm_modes(f) for f in device.fsms}
        self._conditions: dict[str, Any] = {}

    # -------------------------------------------------------------- limits

    def _limits(self) -> dict[str, list[tuple[str, float, float]]]:
        m = self.m
        out: dict[str, list[tuple[str, float, float]]] = {}
        for v in m.vars.values():
            if v.type == "number" and v.range is not None:
                out.setdefault(v.name, []).append((v.name, v.range[0], v.range[1]))
        for c in m.device.controls:
            v = m.setting(c.name)
            if c.range is None or v is None or v == c.name or m.vars[v].type != "number":
                continue
            u = m.vars[v].unit
            lo, hi = (convert(c.range[0], c.unit or u, u), convert(c.range[1], c.unit or u, u))
            if m.vars[v].range != (lo, hi):
                out.setdefault(v, []).append((c.name, lo, hi))
        for p in m.device.parameters:
            v = m.setting(p.applies_to) if p.applies_to else None
            if v is None:
                continue
            u = m.vars[v].unit
            pu = p.unit or u
            tol = 0.0
            if p.tolerance is not None:
                tol = convert(p.tolerance.value, p.tolerance.unit or pu, pu, delta=True)
            lo, hi = convert(p.interval[0] - tol, pu, u), convert(p.interval[1] + tol, pu, u)
            out.setdefault(v, []).append((p.name, min(lo, hi), max(lo, hi)))
        return out

    def _check_limits(self, res: RefResult, var: str, value: Any, step: int) -> None:
        for rule, lo, hi in self.limits.get(var, ()):
            if not lo <= value <= hi:
                res.add("parameter", rule, step)

    # -------------------------------------------------------------- the plan

    def read(self, plan: Any) -> tuple[State, list[Act]]:
        from pydantic import ValidationError

        from macoplanner.ir_schema.plan import Plan

        try:
            doc = plan if isinstance(plan, Plan) else Plan.model_validate(plan)
        except ValidationError as e:
            raise RefInputError(str(e)) from None
        if doc.device != self.device.name:
            raise RefInputError(f"the plan is for {doc.device}")
        x = self.m.defaults()
        for k, v in doc.initial_state.items():
            var = self.m.setting(k)
            if var is None or v is None:
                raise RefInputError(f"initial state: {k} is not a variable with a value")
            x[var] = self._coerce(var, v)
        return x, [self._act(s) for s in doc.steps]

    def _coerce(self, var: str, v: Any) -> Any:
        info = self.m.vars[var]
        if info.type == "enum":
            if not isinstance(v, str) or v not in info.values:
                raise RefInputError(f"{v!r} is not a value of {var}")
            return v
        if info.type == "bool":
            if not isinstance(v, bool):
                raise RefInputError(f"{var} is a boolean")
            return v
        num = _number(v)
        if num is None:
            raise RefInputError(f"{var} is a number")
        try:
            value = convert(num[0], num[1] or info.unit, info.unit)
        except ValueError as e:
            raise RefInputError(str(e)) from None
        if info.range is not None and not info.range[0] <= value <= info.range[1]:
            raise RefInputError(f"{var} = {value} is outside its range")
        return value

    def _act(self, s: Any) -> Act:
        if s.action == "wait":
            return Act("wait", seconds=float(s.seconds))
        if s.action == "verify":
            return Act("verify", condition=self._condition(s.condition))
        c = self.m.controls.get(s.target or "")
        if c is None:
            raise RefInputError(f"unknown control {s.target}")
        if s.action == "move_to":
            return Act("move_to", c.name)
        kind = K.of(c.kind)  # an unknown kind is NO_KIND: passive, it accepts nothing
        allowed = s.action in kind.actions or (s.action == "rotate"
                                                and c.geometry.rotation is not None)
        if kind.passive or c.readonly or not allowed:
            raise RefInputError(f"{s.action} does not apply to {c.name}")
        if s.action == "press":
            return Act("press", c.name)
        positions = self.m.positions(c)
        # a number rotated on a positional control with a rotation range is an angle turned
        # (docs/checker.md): patterns may match it, the setting stays a position
        turned = (s.action == "rotate" and bool(positions) and c.geometry.rotation is not None
                  and not (isinstance(s.value, str) and _number(s.value) is None))
        if (s.action == "toggle" or positions) and not turned:
            if s.unit is not None or not isinstance(s.value, str) or s.value not in positions:
                raise RefInputError(f"{s.value!r} is not a position of {c.name}")
            return Act(s.action, c.name, s.value)
        num = _number(s.value)
        if num is None:
            raise RefInputError(f"rotate({c.name}) needs a number")
        unit = self.m.value_unit(c)
        try:
            value = convert(num[0], s.unit or num[1] or c.unit or unit, unit)
        except ValueError as e:
            raise RefInputError(str(e)) from None
        return Act("rotate", c.name, value, unit)

    def _condition(self, text: Any) -> Any:
        """A verify condition, parsed and checked (parsed once per text)."""
        if isinstance(text, str) and text in self._conditions:
            return self._conditions[text]
        e = self._parse_condition(text)
        if isinstance(text, str):
            self._conditions[text] = e
        return e

    def _parse_condition(self, text: Any) -> Any:
        try:
            e = self.parse(text) if isinstance(text, str) else text
        except Exception as err:  # whatever the given parser raises on bad text
            raise RefInputError(f"verify condition: {err}") from None
        for a in X.atoms_of(e):
            for o in (a.left, a.right) if isinstance(a, X.Cmp) else (a,):
                if isinstance(o, X.Ref) and not self._known(o.name):
                    raise RefInputError(f"verify condition: unknown name {o.name}")
        return e

    def _known(self, name: str) -> bool:
        m = self.m
        return (name in m.vars or name in m.controls or name in m.modes or name in m.params
                or name in ("ON", "OFF")
                or any(name in v.values for v in m.vars.values())
                or any(name in c.positions for c in m.controls.values()))

    # -------------------------------------------------------------- verifying

    def run(self, plan: Any) -> RefResult:
        x, acts = self.read(plan)
        return self.verify(x, acts)

    def verify(self, x0: State, acts: list[Act]) -> RefResult:
        res = RefResult(length=len(acts))
        x = dict(x0)
        res.states.append(x)
        micro: list[list[tuple[State, State, Act | None]]] = []
        for k, act in enumerate(acts, 1):
            new, changes = self._step(res, x, act, k)
            if new is None:
                res.stopped = k
                break
            micro.append(changes)
            x = new
            res.states.append(x)
        self._fsms(res, micro, acts)
        self._rules(res, acts)
        return res

    def _step(self, res: RefResult, x: State, act: Act, k: int
              ) -> tuple[State | None, list[tuple[State, State, Act | None]]]:
        m = self.m
        rules = [a for a in m.device.actions if m.matches(a.pattern, act)]
        failed = False
        for a in rules:
            for req in a.requires:
                if not m.holds(req.condition, x, act):
                    res.add("precondition", f"precondition:{X.pattern_text(a.pattern)}", k)
                    failed = True
        for clause in m.device.safety:
            if any(m.matches(p, act) for p in clause.forbid) and m.holds(clause.trigger, x, act):
                res.add("safety", clause.name, k)
        if act.primitive == "verify" and not m.holds(act.condition, x, None):
            res.add("verify", f"verify:{X.to_text(act.condition)}", k)
        builtin = None
        if act.primitive in ("toggle", "rotate"):
            var = m.setting(act.target or "")
            # a position sets an enum setting, a number a numeric one (an angle turned on a
            # positional control sets nothing)
            if var is not None and isinstance(act.value, str) == (m.vars[var].type == "enum"):
                builtin = (var, act.value)
                if m.vars[var].type == "number":
                    self._check_limits(res, var, act.value, k)
        if failed:
            return None, []
        base = dict(x)
        if builtin is not None:
            base[builtin[0]] = builtin[1]
        effects = [e for a in rules for e in a.effects]
        after = self._apply(res, effects, x, base, act, k)
        changes = [(x, after, act)]
        state = after
        fired = 0
        while True:
            for au in m.device.autos:
                if not m.holds(au.when, state, None):
                    continue
                trial = RefResult()
                nxt = self._apply(trial, au.effects, state, dict(state), None, k)
                if nxt == state:
                    continue
                for key, step in trial.violations.items():
                    res.add(key[0], key[1], step)
                changes.append((state, nxt, None))
                state = nxt
                fired += 1
                if fired > MAX_AUTO_FIRINGS:
                    raise RefSpecError(f"automatic transitions do not reach a fixpoint at "
                                       f"step {k}")
                break
            else:
                return state, changes

    def _apply(self, res: RefResult, effects: list[M.Effect], x: State, base: State,
               act: Act | None, k: int) -> State:
        """Simultaneous effects evaluated on x, written over `base`."""
        m = self.m
        assigned: dict[str, Any] = {}
        deltas: dict[str, float] = {}
        for e in effects:
            if e.when is not None and not m.holds(e.when, x, act):
                continue
            var = m.setting(e.var)
            if var is None:
                raise RefError(f"cannot set {e.var}")
            v = self._value(e.value, x, act, var, e.op != "=")
            if e.op == "=":
                if var in assigned and assigned[var] != v:
                    raise RefSpecError(f"{var} is set to two different values at once")
                assigned[var] = v
            else:
                deltas[var] = deltas.get(var, 0.0) + (v if e.op == "+=" else -v)
        new = dict(base)
        for var, v in assigned.items():
            if var in deltas:
                raise RefSpecError(f"{var} is both set and changed at once")
            new[var] = v
        for var, d in deltas.items():
            new[var] = x[var] + d
        for var in (*assigned, *deltas):
            if m.vars[var].type == "number":
                self._check_limits(res, var, new[var], k)
        return new

    def _value(self, o: Any, x: State, act: Act | None, var: str, delta: bool) -> Any:
        m = self.m
        info = m.vars[var]
        if info.type == "enum" and isinstance(o, X.Ref) and o.name in info.values:
            return o.name
        if isinstance(o, X.BoolLit):
            return o.value
        kind, v, unit = m.operand(o, x, act)
        if info.type != "number":
            return v
        if kind != "number":
            raise RefError(f"{var} is a number")
        return convert(v, unit, info.unit, delta=delta)

    # -------------------------------------------------------------- Safety FSMs

    def _fsms(self, res: RefResult, micro: list[list[tuple[State, State, Act | None]]],
              acts: list[Act]) -> None:
        m = self.m
        for f in m.device.fsms:
            names = self.fsm_modes[f.name]

            def modes(s: State, names: list[str] = names) -> frozenset[str]:
                return frozenset(n for n in names if m.holds(m.modes[n], s, None))

            done = False
            for k, changes in enumerate(micro, 1):
                for before, after, cause in changes:
                    if before == after:
                        continue
                    a, b = modes(before), modes(after)
                    if a == b and len(a) <= 1:
                        continue
                    if not self._legal(f, a, b, before, cause):
                        res.add("fsm", f.name, k)
                        done = True
                        break
                if done:
                    break

    def _legal(self, f: M.Fsm, a: frozenset[str], b: frozenset[str], before: State,
               cause: Act | None) -> bool:
        if len(a) != 1 or len(b) != 1:
            return False  # outside the FSM, or in several of its modes
        (src,), (dst,) = a, b
        m = self.m
        for t in f.transitions:
            if src not in t.sources or t.target != dst:
                continue
            if cause is None:
                if t.trigger is not None:
                    continue
            elif t.trigger is None or not m.matches(t.trigger, cause):
                continue
            if t.guard is None or m.holds(t.guard, before, cause):
                return True
        return False

    # -------------------------------------------------------------- LTLf rules

    def _rules(self, res: RefResult, acts: list[Act]) -> None:
        m = self.m
        complete = res.stopped is None
        n = len(acts)
        if complete:  # L(x0,u1) ... L(x_{N-1},u_N), L_T(x_N)
            positions: list[tuple[State, Act | None]] = [
                (res.states[i], acts[i]) for i in range(n)] + [(res.states[n], None)]
        else:  # up to and including the step whose precondition failed
            positions = [(res.states[i], acts[i]) for i in range(len(res.states))]
        trace = [frozenset(t for t, e in self.atoms.items() if m.holds(e, s, a))
                 for s, a in positions]
        for rule, lt in self.rules:
            pos = lt.violation(trace, complete)
            if pos is None:
                continue
            step = pos + 1 if pos < n else n
            dead = lt.earliest_dead(trace) == pos
            res.ltl[rule.name] = (pos, dead)
            res.add("ltl", rule.name, step)


def _fsm_modes(f: M.Fsm) -> list[str]:
    out: list[str] = []
    for n in ([f.initial] if f.initial else []) + [n for t in f.transitions
                                                    for n in (*t.sources, t.target)]:
        if n not in out:
            out.append(n)
    return out


def _number(v: Any) -> tuple[float, str | None] | None:
    """`30`, `30.5`, `"30"`, `"30 Hz"` as (30.0, unit)."""
    if isinstance(v, bool):
        return None
    if isinstance(v, int | float):
        return float(v), None
    if not isinstance(v, str):
        return None
    parts = v.split()
    if not 1 <= len(parts) <= 2:
        return None
    try:
        return float(parts[0]), parts[1] if len(parts) == 2 else None
    except ValueError:
        return None
