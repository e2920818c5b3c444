"""Names, values, types and units inside conditions, patterns, effects and steps.

A condition is checked against the symbol table: the subject of a comparison (a state variable,
a control with a setting, a mode or a parameter) fixes the type the other side must have; enum
values must belong to that subject (E012); ordering applies to numbers only (E013); quantities
must have a unit of the subject's dimension (E014). Those type rules are the lowering's own
(`semantics.types`): lint walks the spec, resolves names and reports where each rule breaks.
Action patterns must name controls whose kind accepts the action (E017).
"""

from __future__ import annotations

from macoplanner.compiler.lint.context import Lint
from macoplanner.compiler.lint.source import Where
from macoplanner.compiler.semantics import types as T
from macoplanner.compiler.semantics.types import ANY, VType
from macoplanner.compiler.symbols import BOOL
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.span import Span

SUBJECT_KINDS = ("state", "control", "mode", "parameter")
PARAM_NAMES = ("$value", "$seconds")

Params = dict[str, VType]


class Types:
    """Type checking of expressions and actions for one device."""

    def __init__(self, lint: Lint):
        self.lint = lint
        self.sym = lint.symbols
        self.all_values = sorted(self.sym.values)

    # ------------------------------------------------------------------ conditions
    def condition(self, e: X.Expr | None, *, patterns: bool = False,
                  params: Params | None = None) -> None:
        """Check `e` as a boolean condition; action patterns are atoms only in rules."""
        if e is None:
            return
        if isinstance(e, X.Not):
            self.condition(e.arg, patterns=patterns, params=params)
        elif isinstance(e, X.And | X.Or):
            for a in e.args:
                self.condition(a, patterns=patterns, params=params)
        elif isinstance(e, X.Implies):
            self.condition(e.left, patterns=patterns, params=params)
            self.condition(e.right, patterns=patterns, params=params)
        elif isinstance(e, X.Cmp):
            self._cmp(e, params)
        elif isinstance(e, X.Ref):
            self._bare(e)
        elif isinstance(e, X.Pattern):
            if patterns:
                self.pattern(e)
            else:
                self.lint.report("E013", e.span, f"the action pattern '{X.pattern_text(e)}' is "
                                 "not a condition on the state",
                                 "action patterns are atoms of rules, safety clauses and fsm "
                                 "triggers only")

    def _bare(self, r: X.Ref) -> None:
        s = self.sym.get(r.name)
        if s is not None:
            if (s.kind == "mode") or (s.kind == "state" and s.domain == BOOL):
                return
            t = self.subject_type(r, report=False)
            help_ = None
            if t is not None and t.kind == "enum" and t.values:
                help_ = f"compare it with a value: {r.name} == {t.values[0]}"
            elif t is not None and t.kind == "number":
                help_ = f"compare it with a number: {r.name} > 0"
            self.lint.report("E013", r.span, f"'{r.name}' is {T.article(_sym_desc(s))}, not a condition",
                             help_)
            return
        if self._value_used_as(r, "a condition"):
            return
        pool = [n for n in self.sym.names("mode", "state")
                if self.sym.get(n).kind == "mode" or self.sym.domain(n) == BOOL]
        self.lint.report("E010", r.span, f"undefined name '{r.name}'",
                         self.lint.suggest(r.name, pool or self.sym.names(*SUBJECT_KINDS)))

    def _value_used_as(self, r: X.Ref, what: str) -> bool:
        """E013 when `r` names a value where `what` is needed; whether it did."""
        if r.name not in self.sym.values:
            return False
        owner = self._owner_of(r.name)
        self.lint.report("E013", r.span, f"'{r.name}' is a value, not {what}",
                         f"compare a variable with it: {owner} == {r.name}" if owner else None)
        return True

    def _owner_of(self, value: str) -> str | None:
        for n, s in self.sym.symbols.items():
            if s.domain is not None and value in s.domain.values and s.kind != "mode":
                return n
        return None

    def _is_subject(self, o: X.Operand) -> bool:
        if isinstance(o, X.ParamRef):
            return True
        if isinstance(o, X.Ref):
            s = self.sym.get(o.name)
            return s is not None and s.kind in SUBJECT_KINDS
        return False

    def _is_value_of(self, value: X.Operand, subject: X.Operand) -> bool:
        """Whether `value` names a value of `subject`'s enum (`STOPPED == engine`)."""
        if not isinstance(value, X.Ref) or not isinstance(subject, X.Ref):
            return False
        d = self.sym.domain(subject.name)
        return d is not None and d.type == "enum" and value.name in d.values

    def _cmp(self, c: X.Cmp, params: Params | None) -> None:
        left, right = c.left, c.right
        if (not self._is_subject(left) or self._is_value_of(left, right)) and \
                self._is_subject(right):
            left, right = right, left  # `OFF == load`, `0 s < unloaded_run_s`
        lt = self.operand_type(left, params)
        if lt is None:
            return
        if not self.issue(T.ordering(c.op, lt, c.span)):
            self.fits(lt, right, params)

    def operand_type(self, o: X.Operand, params: Params | None) -> VType | None:
        """The type of the subject side of a comparison (None: reported as unusable)."""
        if isinstance(o, X.Quantity):
            if not self.unit_known(o.unit, o.span):
                return None
            return VType("number", unit=o.unit, what=X.operand_text(o))
        if isinstance(o, X.BoolLit):
            return VType("bool", what=X.operand_text(o))
        if isinstance(o, X.ParamRef):
            return self.param_type(o, params)
        return self.subject_type(o)

    def subject_type(self, r: X.Ref, *, report: bool = True) -> VType | None:
        """The type of a state variable, control, mode or parameter used as a value."""
        s = self.sym.get(r.name)
        if s is None:
            if report:
                self._undefined(r)
            return None
        if s.kind == "mode":
            return VType("bool", what=f"mode {r.name}")
        if s.kind not in SUBJECT_KINDS or s.domain is None:
            if report:
                self.lint.report("E013", r.span, f"'{r.name}' is {T.article(_sym_desc(s))} and has no "
                                 "value", "compare state variables, modes, parameters and "
                                 "controls that have a setting (switches, knobs, LEDs, "
                                 "displays)")
            return None
        d = s.domain
        return VType(d.type, d.values, d.unit, d.range, r.name)

    def _undefined(self, r: X.Ref) -> None:
        if self._value_used_as(r, "a variable"):
            return
        self.lint.report("E010", r.span, f"undefined name '{r.name}'",
                         self.lint.suggest(r.name, self.sym.names(*SUBJECT_KINDS)))

    def param_type(self, p: X.ParamRef, params: Params | None) -> VType | None:
        if p.name not in PARAM_NAMES:
            self.lint.report("E010", p.span, f"unknown action argument '{p.name}'",
                             self.lint.suggest(p.name, PARAM_NAMES)
                             or "the arguments are $value and $seconds")
            return None
        if params is None:
            self.lint.report("E010", p.span, f"'{p.name}' is only defined inside an action "
                             "rule", "$value is the value of a toggle or rotate step, $seconds "
                             "the duration of a wait step")
            return None
        if p.name not in params:
            self.lint.report("E010", p.span, f"'{p.name}' is not defined for this action",
                             "$value: toggle and rotate rules; $seconds: wait rules")
            return None
        return params[p.name]

    # ------------------------------------------------------------------ values against a type
    def issue(self, problem: T.Issue | None) -> bool:
        """Report a broken type rule; whether there was one."""
        if problem is None:
            return False
        self.lint.report(problem.code, problem.span, problem.message, problem.help)
        return True

    def fits(self, t: VType, o: X.Operand, params: Params | None = None, *,
             value_code: str = "E012", check_range: bool = False, assign: bool = False) -> bool:
        """Whether operand `o` can be compared with (or, `assign`, written into) something of
        type `t`; reports why not. `value_code` is the code for a value outside the domain."""
        if isinstance(o, X.ParamRef):
            pt = self.param_type(o, params)
            return pt is None or not self.issue(T.compatible(t, pt, o.span, assign=assign))
        if t.kind == "enum" and isinstance(o, X.Ref) and o.name in t.values:
            return True  # values have their own namespace: mode STOPPED, value STOPPED
        if isinstance(o, X.Ref) and self._is_subject(o):
            st = self.subject_type(o)
            return st is None or not self.issue(T.compatible(t, st, o.span, assign=assign))
        return not self.issue(T.literal(t, o, self.all_values, value_code=value_code,
                                        check_range=check_range))

    def unit_known(self, unit: str | None, where: Span | None) -> bool:
        return not self.issue(T.unit_known(unit, where))

    def same_dim(self, t: VType, q: X.Quantity) -> bool:
        return not self.issue(T.same_dimension(t, q))

    def in_range(self, t: VType, q: X.Quantity, code: str) -> bool:
        return not self.issue(T.in_range(t, q, code))

    # ------------------------------------------------------------------ actions
    def pattern(self, p: X.Pattern) -> None:
        """An action pattern: its target, the kind fit, and its value."""
        prim = p.primitive
        if prim == "wait":
            if p.target is not None:
                self.lint.report("E013", p.target.span, "wait takes no control",
                                 "write `wait` alone; its duration is $seconds")
            return
        control: M.Control | None = None
        kinds: tuple[str, ...] = ()
        t = p.target
        if isinstance(t, X.TargetName):
            control = self.target(t.name, t.span, prim, "E010")
        elif isinstance(t, X.TargetKind):
            if t.control_kind not in K.KINDS:
                self.lint.report("E010", t.span, f"unknown control kind '{t.control_kind}'",
                                 self.lint.suggest(t.control_kind, K.KINDS)
                                 or f"the kinds are {T.listing(list(K.KINDS))}")
            else:
                kinds = (t.control_kind,)
                if prim in K.OPERATIONS and prim not in K.KINDS[t.control_kind].actions:
                    self.lint.report("E017", t.span, f"{prim} does not apply to "
                                     f"{t.control_kind} controls", _fits_help(prim))
        if p.value is None or isinstance(p.value, X.Wildcard):
            return
        if prim in ("press", "move_to"):
            self.lint.report("E013", p.value.span, f"{prim} takes no value")
            return
        if control is not None:
            self.control_value(control, p.value, prim)
        elif isinstance(p.value, X.Ref):
            pool = self.all_values if not kinds else [
                v for c in self.lint.device.controls if c.kind in kinds for v in c.positions]
            if p.value.name not in pool and p.value.name not in self.all_values:
                self.lint.report("E012", p.value.span, f"'{p.value.name}' is not a position "
                                 "of any control", self.lint.suggest(p.value.name, pool))

    def target(self, name: str, where: Where | Span | None, prim: str,
               unknown_code: str) -> M.Control | None:
        """Resolve an action's target control and check that its kind accepts `prim`."""
        control = self.sym.control(name)
        if control is None:
            s = self.sym.get(name)
            hint = self.lint.suggest(name, self.sym.names("control"))
            if s is not None and hint is None:
                hint = f"'{name}' is {T.article(_sym_desc(s))}; actions act on controls"
            self.lint.report(unknown_code, where, f"undefined control '{name}'", hint)
            return None
        if prim in ("move_to", "verify", "wait"):
            return control
        k = K.KINDS.get(control.kind)  # an unknown kind (E010) accepts no primitive
        if k is not None and k.passive:
            self.lint.report("E017", where, f"{prim} does not apply to {name}, "
                             f"{T.article(control.kind)}", "LEDs, displays and sensors accept no action; "
                             "use verify to read them")
            return None
        if control.readonly:
            self.lint.report("E017", where, f"{name} is read-only; it cannot be "
                             f"{_past(prim)}", "a read-only control reports a status (e.g. a "
                             "door interlock); the operator cannot actuate it")
            return None
        fits = (k is not None and prim in k.actions) or (prim == "rotate" and (
            control.geometry.rotation is not None or control.angles is not None))
        if not fits:
            self.lint.report("E017", where, f"{prim} does not apply to {name}, "
                             f"{T.article(control.kind)}", _fits_help(prim))
            return None
        return control

    def control_value(self, control: M.Control, v: X.Ref | X.Quantity, prim: str) -> None:
        """A toggle/rotate value: a position of the control, or a number in its unit/range."""
        d = self.sym.domain(control.name)
        if prim == "rotate" and isinstance(v, X.Quantity) and (d is None or d.type != "number"):
            g, a = control.geometry, control.angles
            if g.rotation is None and (a is None or not a.angles):
                self.lint.report("E013", v.span, f"{control.name} has positions, not a "
                                 "numeric setting", f"rotate it to one of "
                                 f"{T.listing(control.positions)}")
                return
            if g.rotation is not None:
                unit, rng = g.rotation_unit, g.rotation
            else:  # an angle then means the position it points at (docs: "Angles")
                assert a is not None
                unit = a.unit
                rng = (min(a.angles), max(a.angles))
            t = VType("number", unit=unit or "deg", range=rng,
                      what=f"the rotation of {control.name}")
            self.fits(t, v, check_range=True)
            return
        if d is None:
            return
        t = VType(d.type, d.values, d.unit, d.range, control.name)
        if prim == "toggle" and t.kind == "number":
            self.lint.report("E017", v.span, f"toggle does not apply to {control.name}, which "
                             "has a numeric setting", "use rotate")
            return
        self.fits(t, v, check_range=True)

    def call(self, c: M.ActionCall, unknown_code: str) -> None:
        """A concrete step (procedure or test): target, kind, value, condition, duration."""
        if c.primitive == "verify":
            self.condition(c.condition)
            return
        if c.primitive == "wait":
            q = c.seconds
            if q is not None:
                t = VType("number", unit="s", what="a wait")
                if self.unit_known(q.unit, q.span) and self.same_dim(t, q) and q.value < 0:
                    self.lint.report("E013", q.span, "wait needs a non-negative duration")
            return
        if c.target is None:
            return
        where = self.lint.at(c, "target")
        control = self.target(c.target, where, c.primitive, unknown_code)
        if control is not None and c.value is not None:
            self.control_value(control, c.value, c.primitive)

    def action_params(self, p: X.Pattern) -> Params:
        """`$value` / `$seconds` inside an action rule, typed by the rule's pattern."""
        if p.primitive == "wait":
            return {"$seconds": VType("number", unit="s", what="$seconds")}
        if p.primitive not in ("toggle", "rotate"):
            return {}
        t = ANY
        if isinstance(p.target, X.TargetName):
            d = self.sym.domain(p.target.name)
            c = self.sym.control(p.target.name)
            if d is not None and c is not None:
                t = VType(d.type, d.values, d.unit, d.range, "$value")
                if p.primitive == "rotate" and d.type != "number" and (
                        c.geometry.rotation or c.angles):
                    t = ANY  # a rotary lever: angle or position
        return {"$value": VType(t.kind, t.values, t.unit, t.range, "$value")}

    def effect(self, e: M.Effect, params: Params | None) -> None:
        """`set VAR op value [when C]`: VAR is a state (or a control's setting)."""
        where = self.lint.at(e, "var")
        s = self.sym.get(e.var)
        t: VType | None = None
        settable = s is not None and (s.kind == "state" or (
            s.kind == "control" and s.var is not None and s.domain is not None
            and isinstance(s.item, M.Control) and not K.of(s.item.kind).lamp))
        if s is not None and settable:
            d = s.domain
            assert d is not None
            t = VType(d.type, d.values, d.unit, d.range, e.var)
        elif s is not None:
            self.lint.report("E013", where, f"'{e.var}' is {T.article(_sym_desc(s))}; effects set "
                             "state variables")
        else:
            pool = self.sym.names("state") + [c.name for c in self.lint.device.controls
                                              if self.sym.get(c.name).var]
            self.lint.report("E010", where, f"undefined state variable '{e.var}'",
                             self.lint.suggest(e.var, pool))
        if t is not None and not self.issue(T.delta(e.op, t, e.span)):
            self.fits(t, e.value, params, check_range=e.op == "=", assign=True)
        self.condition(e.when, params=params)


# ------------------------------------------------------------------ helpers


def _sym_desc(s: object) -> str:
    kind = getattr(s, "kind", "name")
    d = getattr(s, "domain", None)
    item = getattr(s, "item", None)
    if kind == "state" and d is not None:
        return f"{d.type} state variable"
    if kind == "control" and isinstance(item, M.Control):
        return item.kind
    return {"fsm": "fsm", "procedure": "procedure", "safety": "safety clause",
            "rule": "rule", "test": "test", "auto": "auto transition",
            "parameter": "parameter", "mode": "mode"}.get(kind, kind)


def _fits_help(prim: str) -> str:
    kinds = ", ".join(sorted(k.name for k in K.KINDS.values() if prim in k.actions))
    extra = " (and controls with a rotation range)" if prim == "rotate" else ""
    return f"{prim} applies to {kinds}{extra}"


def _past(prim: str) -> str:
    return {"press": "pressed", "toggle": "toggled", "rotate": "rotated"}.get(prim, "used")
