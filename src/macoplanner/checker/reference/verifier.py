"""The reference verifier's rollout and checks, in the order docs/spec-language.md gives them.

One step u in state x (the rollout f̂):

1. every action rule whose pattern matches u applies; a false `requires` (in x) is a
   `precondition` violation; a safety clause whose trigger holds in x and that forbids a
   pattern u matches is a `safety` violation; `verify(c)` with c false in x is a `verify`
   violation; the number toggle/rotate writes must respect the limits of its variable;
2. a failing precondition stops the rollout after this step (nothing later is modelled);
3. otherwise the built-in setting is written, then every `set` of the matching rules,
   evaluated on x, is applied at once (`+=` adds to the value in x); each number written must
   respect its variable's limits: a `parameter` violation otherwise;
4. then the first `auto` (spec order) whose `when` holds and whose effects change the state
   applies, repeatedly, to a fixpoint.

Each change of state, the step's own and each auto's, is a move the Safety FSMs must allow.
The trace for the rules is σ = ⟨L(x0,u1), …, L(x_{N-1},u_N), L_T(x_N)⟩ (no terminal letter
when the rollout stopped). Every violation is reported once per (kind, rule), at its earliest
step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from macoplanner.checker.reference.ltl import LtlRule
from macoplanner.checker.reference.model import Act, Model, RefError, State, Value, convert
from macoplanner.checker.reference.plan import read_plan
from macoplanner.checker.reference.timed import late
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import ltlf
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.plan import Plan

#: Automatic transitions one step may fire before the chain counts as not reaching a fixpoint.
MAX_AUTO_FIRINGS = 100


class RefSpecError(Exception):
    """The action model cannot be executed (two values for one variable, an auto cycle)."""


@dataclass(frozen=True)
class Move:
    """One change of state: a step's own (`cause` its action) or an auto's (`cause` None)."""

    before: State
    after: State
    cause: Act | None


@dataclass
class RefResult:
    """What the reference found; `ltl` and `states` also feed fuzz's prefix-closure checks."""

    violations: dict[tuple[str, str], int] = field(default_factory=dict)  # earliest step
    stopped: int | None = None  # the step whose precondition failed
    ltl: dict[str, tuple[int, bool]] = field(default_factory=dict)  # rule -> (position, doomed)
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

    Rules come as the IR's LTLf trees with typed atoms. The one text the reference meets is a
    plan's `verify` condition: `parse_condition` (the spec grammar's, handed in by the caller
    so that this package imports only the IR) turns it into an IR expression, and raises on
    a text that does not parse."""

    def __init__(self, device: M.Device, parse_condition: Callable[[str], X.Expr]) -> None:
        self.device = device
        self.m = Model(device)
        self.parse_condition = parse_condition
        self.rules: list[tuple[M.Rule, LtlRule, list[tuple[str, X.Expr]]]] = []
        for rule in device.rules:
            ltl = LtlRule(rule.formula)
            # every atom as written: a time bound reads those the formula may not need
            written = {g.text: g for g in ltlf.subformulas(rule.formula)
                       if isinstance(g, ltlf.Atom)}
            for a in ltl.atoms:
                written.setdefault(a.text, a)
            atoms = [(t, _typed(a)) for t, a in written.items()]
            self.rules.append((rule, ltl, atoms))

    def run(self, plan: Plan | dict[str, Any]) -> RefResult:
        x, acts = read_plan(self.m, plan, self.parse_condition)
        return self.verify(x, acts)

    # -------------------------------------------------------------- the rollout

    def verify(self, x0: State, acts: list[Act]) -> RefResult:
        res = RefResult(length=len(acts), states=[x0])
        moves: list[list[Move]] = []  # per step taken
        x = x0
        for k, act in enumerate(acts, 1):
            rules = [a for a in self.device.actions if self.m.matches(a.pattern, act)]
            failed = self.check_preconditions(res, rules, x, act, k)
            failed = self.check_pointer(res, act, k) or failed
            self.check_safety(res, x, act, k)
            self.check_verify(res, x, act, k)
            setting = self.setting_written(act)
            self.check_limits(res, list(setting), setting, k)
            if failed:
                res.stopped = k
                break
            effects = [e for a in rules for e in a.effects]
            after, written = self.apply(effects, x, {**x, **setting}, act)
            self.check_limits(res, written, after, k)
            step_moves = [Move(x, after, act)] + self.autos(res, after, k)
            moves.append(step_moves)
            x = step_moves[-1].after
            res.states.append(x)
        for fsm in self.device.fsms:
            self.check_fsm(res, fsm, moves)
        self.check_rules(res, acts)
        return res

    def check_pointer(self, res: RefResult, act: Act, k: int) -> bool:
        """An angle at no position of a positional control (between detents, or past the
        rotation range) is a violation, and what the device does then is unknown: stop."""
        c = self.m.controls.get(act.target or "")
        if (act.primitive != "rotate" or c is None or c.angles is None or not c.positions
                or isinstance(act.value, str) or act.value is None):
            return False
        rule = self.m.pointer(c, float(act.value))[1]
        if rule is None:
            return False
        res.add("parameter", rule, k)
        return True

    def setting_written(self, act: Act) -> State:
        """The built-in setting of toggle/rotate ({} or {var: value}): a position sets an enum
        variable, a number a numeric one (an angle turned on a positional control sets
        nothing)."""
        if act.primitive not in ("toggle", "rotate") or act.value is None:
            return {}
        var = self.m.setting(act.target or "")
        if var is None or isinstance(act.value, str) != (self.m.vars[var].type == "enum"):
            return {}
        return {var: act.value}

    def apply(self, effects: list[M.Effect], x: State, base: State, act: Act | None
              ) -> tuple[State, list[str]]:
        """Simultaneous effects, evaluated on x and written over `base`; also the variables
        they wrote."""
        assigned: dict[str, Value] = {}
        deltas: dict[str, float] = {}
        for e in effects:
            if e.when is not None and not self.m.holds(e.when, x, act):
                continue
            var = self.m.setting(e.var)
            if var is None:
                raise RefError(f"cannot set {e.var}")
            v = self.effect_value(e.value, x, act, var, e.op != "=")
            if e.op == "=":
                if var in assigned and assigned[var] != v:
                    raise RefSpecError(f"{var} is set to two different values at once")
                assigned[var] = v
            else:
                deltas[var] = deltas.get(var, 0.0) + (v if e.op == "+=" else -v)  # type: ignore[operator]
        new = dict(base)
        for var, v in assigned.items():
            if var in deltas:
                raise RefSpecError(f"{var} is both set and changed at once")
            new[var] = v
        for var, d in deltas.items():
            new[var] = x[var] + d  # type: ignore[operator]
        return new, [*assigned, *deltas]

    def effect_value(self, o: X.Operand, x: State, act: Act | None, var: str, delta: bool
                     ) -> Value:
        """An effect's right-hand side as a value of `var` (a delta for += and -=)."""
        info = self.m.vars[var]
        if info.type == "enum" and isinstance(o, X.Ref) and o.name in info.values:
            return o.name
        if isinstance(o, X.BoolLit):
            return o.value
        kind, v, unit = self.m.operand(o, x, act)
        if info.type != "number":
            return v
        if kind != "number":
            raise RefError(f"{var} is a number")
        return convert(v, unit, info.unit, delta=delta)  # type: ignore[arg-type]

    def autos(self, res: RefResult, x: State, k: int) -> list[Move]:
        """Automatic transitions after step k, to a fixpoint: each time, the first auto in
        spec order whose `when` holds and whose effects change the state."""
        moves: list[Move] = []
        for _ in range(MAX_AUTO_FIRINGS + 1):
            for auto in self.device.autos:
                if self.m.holds(auto.when, x, None):
                    new, written = self.apply(list(auto.effects), x, x, None)
                    if new != x:
                        break
            else:
                return moves
            self.check_limits(res, written, new, k)
            moves.append(Move(x, new, None))
            x = new
        raise RefSpecError(f"automatic transitions do not reach a fixpoint at step {k}")

    # -------------------------------------------------------------- the checks

    def check_preconditions(self, res: RefResult, rules: list[M.ActionRule], x: State,
                            act: Act, k: int) -> bool:
        """Every `requires` of the matching action rules holds in x; False if one fails."""
        failed = False
        for a in rules:
            for req in a.requires:
                if not self.m.holds(req.condition, x, act):
                    res.add("precondition", f"precondition:{X.pattern_text(a.pattern)}", k)
                    failed = True
        return failed

    def check_safety(self, res: RefResult, x: State, act: Act, k: int) -> None:
        """No clause whose trigger holds in x forbids a pattern the action matches."""
        for clause in self.device.safety:
            if (any(self.m.matches(p, act) for p in clause.forbid)
                    and self.m.holds(clause.trigger, x, act)):
                res.add("safety", clause.name, k)

    def check_verify(self, res: RefResult, x: State, act: Act, k: int) -> None:
        """A verify step's condition holds in x."""
        if act.condition is not None and not self.m.holds(act.condition, x, None):
            res.add("verify", f"verify:{X.to_text(act.condition)}", k)

    def check_limits(self, res: RefResult, written: list[str], x: State, k: int) -> None:
        """Every number written lies within each limit on its variable."""
        for var in written:
            if self.m.vars[var].type != "number":
                continue
            for name, lo, hi in self.m.limits(var):
                if not lo <= x[var] <= hi:  # type: ignore[operator]
                    res.add("parameter", name, k)

    def check_fsm(self, res: RefResult, fsm: M.Fsm, moves: list[list[Move]]) -> None:
        """Every move that enters, leaves or changes the FSM's mode is one of its transitions
        (the first move that is not one is the violation). Its modes are those `initial`
        and its transitions name; being in two of them at once is never allowed."""
        names = list(dict.fromkeys([*([fsm.initial] if fsm.initial else []),
                                    *(n for t in fsm.transitions for n in (*t.sources, t.target))]))
        for k, step_moves in enumerate(moves, 1):
            for move in step_moves:
                if move.before == move.after:
                    continue
                a = [n for n in names if self.m.holds(self.m.modes[n], move.before, None)]
                b = [n for n in names if self.m.holds(self.m.modes[n], move.after, None)]
                if a == b and len(a) <= 1:
                    continue
                if len(a) != 1 or len(b) != 1 or not self.transition(fsm, a[0], b[0], move):
                    res.add("fsm", fsm.name, k)
                    return

    def transition(self, fsm: M.Fsm, src: str, dst: str, move: Move) -> bool:
        """Some transition src -> dst allows the move: a triggered one whose trigger matches
        the step's action, or an untriggered one for an auto; its guard holding before."""
        for t in fsm.transitions:
            if src not in t.sources or t.target != dst:
                continue
            if move.cause is None:
                if t.trigger is not None:
                    continue
            elif t.trigger is None or not self.m.matches(t.trigger, move.cause):
                continue
            if t.guard is None or self.m.holds(t.guard, move.before, move.cause):
                return True
        return False

    def check_rules(self, res: RefResult, acts: list[Act]) -> None:
        """Each LTLf rule on σ: violated at its earliest doomed position, or at step N for an
        eventuality still open at the end; position i is step i + 1, the terminal one N."""
        n = len(acts)
        complete = res.stopped is None
        # (x_i, u_{i+1}) and the terminal (x_N, no action); a stopped rollout's states end
        # at x_{k-1}, so its trace ends with the step k whose precondition failed
        positions: list[tuple[State, Act | None]] = list(zip(res.states, [*acts, None],
                                                             strict=False))
        # seconds waited after each position, for the steps taken (a stopped one is not)
        waits = [a.seconds or 0.0 if a.primitive == "wait" else 0.0
                 for a in acts[:len(res.states) - 1]]
        for rule, ltl, atoms in self.rules:
            trace = [frozenset(t for t, e in atoms if self.m.holds(e, x, a))
                     for x, a in positions]
            found = ltl.violation(trace, complete)
            k = late(rule, trace, waits)
            if k is not None and (found is None or k <= found[0]):
                found = (k, True)  # too late, whatever follows
            if found is not None:
                res.ltl[rule.name] = found
                res.add("ltl", rule.name, found[0] + 1 if found[0] < n else n)


def _typed(atom: ltlf.Atom) -> X.Expr:
    """What a rule atom says (the parser types every atom it builds)."""
    if atom.expr is None:
        raise RefSpecError(f"rule atom '{atom.text}' has no condition")
    return atom.expr
