"""IR → compiled device model: everything the verifier needs, resolved once, as plain data.

Names are resolved through `compiler.symbols` (the one symbol table), conditions lowered by
`conditions.Lowerer`, units converted by pint at compile time only, LTLf rules translated to
DFAs and tabulated into integer transition tables (`rules.py`), and every condition,
effect value, mode function and the trace-labeling function generated as one Python module
whose code object is stored (marshal) with the model. The result holds no pydantic objects,
no closures and no pint quantities, so it pickles into the on-disk cache (`cache.py`) and a
warm `macoplanner check` never imports lark, pint or the IR models.
"""

from __future__ import annotations

import contextlib
import marshal
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.definitions import Definitions, verify_table
from macoplanner.compiler.semantics.patterns import PatternTable, pattern_key
from macoplanner.compiler.semantics.rules import AtomC, RuleC, lower_rules
from macoplanner.compiler.semantics.symtab import ControlInfo, SlotInfo, Source, Symbols
from macoplanner.compiler.semantics.unitconv import UnitTable, build_table
from macoplanner.compiler.semantics.values import UNKNOWN, fmt_number
from macoplanner.grammar.diagnostics import SpecError
from macoplanner.ir_schema import kinds as K

if TYPE_CHECKING:
    from macoplanner.compiler.semantics.types import VType
    from macoplanner.ir_schema import model as M


class CompileError(SpecError):
    """The spec loads but cannot be compiled for checking; carries `Diagnostic`s (exit 2)."""


@dataclass(frozen=True)
class ReqC:
    cond: int
    text: str
    message: str | None
    source: Source | None


@dataclass(frozen=True)
class EffC:
    slot: int
    op: str  # "=", "+=", "-="
    value: C.Term
    vfn: int  # index of the generated value function
    when: int | None
    text: str
    source: Source | None


@dataclass(frozen=True)
class ActionRuleC:
    pattern: int
    pattern_text: str
    requires: tuple[ReqC, ...]
    effects: tuple[EffC, ...]
    source: Source | None


@dataclass(frozen=True)
class AutoC:
    name: str
    when: int
    effects: tuple[EffC, ...]
    source: Source | None


@dataclass(frozen=True)
class SafetyC:
    name: str
    trigger: int
    trigger_text: str
    forbid: int  # mask of pattern bits
    text: str
    source: Source | None


@dataclass(frozen=True)
class TransC:
    sources: tuple[int, ...]
    target: int
    trigger: int | None  # pattern index; None = auto
    guard: int | None
    guard_text: str | None
    text: str
    source: Source | None


@dataclass(frozen=True)
class FsmC:
    name: str
    modes: tuple[str, ...]
    mode_conds: tuple[int, ...]
    transitions: tuple[TransC, ...]
    initial: str | None
    deps: frozenset[int]
    source: Source | None


@dataclass(frozen=True)
class LimitC:
    """A value range every write to `slot` must respect (a parameter, or a variable's or a
    knob's declared range), in the slot's unit, tolerance included."""

    rule: str
    kind: str  # "parameter" | "range"
    slot: int
    lo: float
    hi: float
    text: str
    source: Source | None


@dataclass
class CompiledDevice:
    name: str
    title: str | None
    symbols: Symbols
    units: UnitTable
    patterns: PatternTable
    conds: list[C.LCond]
    values: list[C.Term]
    defaults: list[Any]
    actions: tuple[ActionRuleC, ...]
    autos: tuple[AutoC, ...]
    safety: tuple[SafetyC, ...]
    fsms: tuple[FsmC, ...]
    limits: tuple[LimitC, ...]
    atoms: tuple[AtomC, ...]
    rules: tuple[RuleC, ...]
    code: bytes = b""
    files: tuple[str, ...] = field(default=())
    # canonical text → lowered condition, for the one-atom conditions a plan's `verify` step
    # usually has (`LED_ON == OFF`, `load == ON`, `voltage_ok`): no parser on the check path
    verify_table: dict[str, C.LCond] = field(default_factory=dict)
    # fact declared `= unknown` → the value no constraint reads as permitting (facts.py): what
    # reachability assumes of a fact its task does not confirm
    restrictive: dict[str, bool] = field(default_factory=dict)

    def rule_names(self) -> list[str]:
        """Everything `test` coverage counts: LTLf rules, safety clauses, Safety FSMs."""
        return ([r.name for r in self.rules] + [s.name for s in self.safety]
                + [f.name for f in self.fsms])


# ------------------------------------------------------------------ compile


def control_actions(c: Any) -> frozenset[str]:
    """The primitives (besides move_to) an IR control accepts, as lint checks them (E017):
    its kind's, and rotate for any control with a rotation range; a passive kind, an unknown
    one and a read-only control none."""
    k = K.of(c.kind)
    if k.passive or c.readonly:
        return frozenset()
    acts = set(k.actions)
    if c.geometry.rotation is not None or c.angles is not None:
        acts.add("rotate")
    return frozenset(acts)


def source_of(item: M.Item) -> Source | None:
    p = getattr(item, "provenance", None)
    if p is None:
        return None
    return (p.file or p.manual, (p.lines[0], p.lines[1]), p.quote)


class _Compiler:
    def __init__(self, device: M.Device) -> None:
        from macoplanner.compiler.symbols import SymbolTable, implicit_states

        self.device = device
        self.table = SymbolTable.of(device)
        self.diags: list[Any] = []
        self.conds: list[C.LCond] = []
        self._cond_index: dict[C.LCond, int] = {}
        self.values: list[C.Term] = []
        self.patterns = PatternTable()
        states = list(device.states)
        declared = {s.name for s in states}
        self.implicit = [s for s in implicit_states(device) if s.name not in declared]
        self.statevars = states + self.implicit
        units: set[str | None] = set()
        for s in self.statevars:
            units.add(s.unit)
        for c in device.controls:
            units.update((c.unit, c.geometry.rotation_unit, c.angles and c.angles.unit))
        for p in device.parameters:
            units.add(p.unit)
            for q in (p.nominal, p.tolerance):
                if q is not None:
                    units.add(q.unit)
        units.update(_quantity_units(device))
        self.units = build_table(units)

    # -- diagnostics
    def error(self, code: str, message: str, span: Any, help: str | None = None) -> None:
        from macoplanner.grammar.diagnostics import Diagnostic

        if span is None:
            span = self.device.span
        file = span.file if span is not None else (self.device.files or ("<spec>",))[0]
        line, col = (span.line, span.column) if span is not None else (1, 1)
        end_line, end_col = (span.end_line, span.end_column) if span is not None else (1, 2)
        self.diags.append(Diagnostic(file, line, col, end_line, end_col, "error", code,
                                     f"{self.device.name}: {message}", help))

    def lower_error(self, e: C.LowerError, fallback: Any) -> None:
        self.error(e.code, e.message, e.span or fallback, e.help)

    def cond(self, lowered: C.LCond) -> int:
        i = self._cond_index.get(lowered)
        if i is None:
            i = self._cond_index[lowered] = len(self.conds)
            self.conds.append(lowered)
        return i

    def value(self, term: C.Term) -> int:
        self.values.append(term)
        return len(self.values) - 1

    def _angles(self, c: M.Control) -> dict[str, Any]:
        """ControlInfo's angle fields: the pointer angles in their own unit, and the range a
        numeric rotate may reach (the rotation range in that unit, else the detents')."""
        a = c.angles
        if a is None or not a.angles or not c.positions:
            return {}
        g = c.geometry
        values = a.angles
        rng = (min(values) - a.tolerance, max(values) + a.tolerance)
        if g.rotation is not None:
            # lint reports angles and a rotation of other dimensions (E014)
            with contextlib.suppress(ValueError):
                rng = (self.units.convert(g.rotation[0], g.rotation_unit, a.unit),
                       self.units.convert(g.rotation[1], g.rotation_unit, a.unit))
        return {"angles": a.pairs, "detent": a.tolerance, "angle_range": rng,
                "rot_unit": a.unit, "angle_source": source_of(a)}

    # -- symbols
    def symbols(self) -> Symbols:
        from macoplanner.compiler.symbols import control_var

        d = self.device
        implicit_names = {s.name for s in self.implicit}
        slots = []
        for s in self.statevars:
            slots.append(SlotInfo(s.name, s.type, tuple(s.values), s.unit,
                                  tuple(s.range) if s.range else None, source_of(s),
                                  implicit=s.name in implicit_names))
        index = {s.name: i for i, s in enumerate(slots)}
        controls: dict[str, ControlInfo] = {}
        for c in d.controls:
            var = control_var(c)
            slot = index.get(var) if var is not None else None
            angles = self._angles(c)
            controls[c.name] = ControlInfo(
                c.name, c.kind, slot, tuple(c.positions), c.unit,
                tuple(c.range) if c.range else None, c.readonly, None, None,
                shows=c.shows is not None, actions=control_actions(c),
                rot_unit=angles.pop("rot_unit", c.geometry.rotation_unit
                                    if c.geometry.rotation is not None else None),
                rotatable=c.geometry.rotation is not None, **angles)
        params: dict[str, tuple[float, str | None]] = {}
        targets: dict[str, int] = {}
        for p in d.parameters:
            if p.nominal is not None:
                params[p.name] = (p.nominal.value, p.nominal.unit)
            if p.applies_to is not None:
                t = index.get(p.applies_to)
                if t is None and p.applies_to in controls:
                    t = controls[p.applies_to].slot
                if t is not None:
                    targets[p.name] = t
        values = set(self.table.values)
        sym = Symbols(tuple(slots), controls, {}, {}, params, targets, frozenset(values),
                      {n: s.kind for n, s in self.table.symbols.items()})
        # Modes and LEDs may refer to each other: each is lowered on first use (refusing
        # cycles) and stored in the symbols for every later condition.
        defs = Definitions(self, sym)
        for name in [*defs.modes, *defs.leds]:
            defs.lower(name, None)
        for c in d.controls:  # an LED without `lit` is never lit
            if K.of(c.kind).lamp and sym.controls[c.name].lit is None:
                sym.controls[c.name] = replace(sym.controls[c.name], lit=C.FALSE,
                                               lit_text="false")
        return sym

    # -- defaults
    def defaults(self, sym: Symbols) -> list[Any]:
        from macoplanner.ir_schema import expr as X

        out: list[Any] = []
        for s, info in zip(self.statevars, sym.slots, strict=True):
            d = s.default
            if s.unknown_default:  # a fact the state must give: fail closed until it does
                out.append(UNKNOWN)
                continue
            if info.type == "enum":
                v: Any = d.name if isinstance(d, X.Ref) else (info.values[0] if info.values
                                                              else None)
                if v not in info.values:
                    self.error("E016", f"default of {s.name} is not one of its values", s.span)
            elif info.type == "bool":
                v = d.value if isinstance(d, X.BoolLit) else False
            else:
                if isinstance(d, X.Quantity):
                    try:
                        v = self.units.convert(d.value, d.unit, info.unit)
                    except ValueError as e:
                        self.error("E014", str(e), s.span)
                        v = 0.0
                elif d is None:
                    v = float(info.range[0]) if info.range else 0.0
                else:
                    self.error("E013", f"default of {s.name} is not a number", s.span)
                    v = 0.0
                v = float(v)
            out.append(v)
        return out

    # -- action model
    def value_type(self, sym: Symbols, pattern: Any) -> VType | None:
        from macoplanner.compiler.semantics.types import VType
        from macoplanner.ir_schema import expr as X

        if pattern.primitive not in ("toggle", "rotate"):
            return None
        t = pattern.target
        if isinstance(t, X.TargetName) and t.name in sym.controls:
            c = sym.controls[t.name]
            if c.slot is not None:
                info = sym.slots[c.slot]
                return VType(info.type, info.values, info.unit)
            if c.positions:
                return VType("enum", c.positions)
        return VType("any")

    def effects(self, sym: Symbols, low: C.Lowerer, effects: Any) -> tuple[EffC, ...]:
        from macoplanner.ir_schema import expr as X

        out = []
        for e in effects:
            slot = sym.slot_of(e.var)
            c = sym.controls.get(e.var)
            if slot is None or (c is not None and c.shows):
                self.error("E010", f"cannot set '{e.var}': not a state variable or a control "
                           "with a setting", e.span)
                continue
            try:
                term = low.lower_value(e.value, slot, e.op != "=", e.span)
                when = self.cond(low.lower(e.when)) if e.when is not None else None
            except C.LowerError as err:
                self.lower_error(err, e.span)
                continue
            text = f"set {e.var} {e.op} {X.operand_text(e.value)}"
            if e.when is not None:
                text += f" when {X.to_text(e.when)}"
            out.append(EffC(slot, e.op, term, self.value(term), when, text, source_of(e)))
        return tuple(out)

    def compile(self) -> CompiledDevice:
        from macoplanner.compiler.semantics.facts import restrictive
        from macoplanner.ir_schema import expr as X

        d = self.device
        sym = self.symbols()
        self.sym = sym
        defaults = self.defaults(sym)
        base = C.Lowerer(sym, self.units, self.patterns)

        actions = []
        for a in d.actions:
            pidx = self.patterns.index(a.pattern)
            low = base.with_args(self.value_type(sym, a.pattern), a.pattern.primitive == "wait")
            reqs = []
            for r in a.requires:
                try:
                    reqs.append(ReqC(self.cond(low.lower(r.condition)), X.to_text(r.condition),
                                     r.message, source_of(r) or source_of(a)))
                except C.LowerError as e:
                    self.lower_error(e, r.span)
            actions.append(ActionRuleC(pidx, X.pattern_text(a.pattern), tuple(reqs),
                                       self.effects(sym, low, a.effects), source_of(a)))

        autos = []
        for au in d.autos:
            try:
                when = self.cond(base.lower(au.when))
            except C.LowerError as e:
                self.lower_error(e, au.span)
                continue
            autos.append(AutoC(au.name, when, self.effects(sym, base, au.effects),
                               source_of(au)))
        self.autos = autos

        safety = []
        for k in d.safety:
            try:
                trig = self.cond(base.lower(k.trigger))
            except C.LowerError as e:
                self.lower_error(e, k.span)
                continue
            mask = 0
            for p in k.forbid:
                mask |= 1 << self.patterns.index(p)
            forbid = ", ".join(X.pattern_text(p) for p in k.forbid)
            safety.append(SafetyC(k.name, trig, X.to_text(k.trigger), mask,
                                  f"when {X.to_text(k.trigger)} forbid {forbid}", source_of(k)))

        fsms = [self.fsm(sym, base, f) for f in d.fsms]
        limits = self.limits(sym)
        self.limit_list = limits
        atoms, rules = lower_rules(self, d.rules, base, source_of)
        code = self.generate(sym, fsms, atoms)
        table = verify_table(sym, self.units)
        if self.diags:
            raise CompileError(self.diags)
        return CompiledDevice(
            d.name, d.title, sym, self.units, self.patterns, self.conds, self.values, defaults,
            tuple(actions), tuple(autos), tuple(safety), tuple(fsms), tuple(limits),
            tuple(atoms), tuple(rules), code, tuple(d.files), table,
            {n: v for n, v in restrictive(d).items()
             if (s := d.state(n)) is not None and s.unknown_default})

    def fsm(self, sym: Symbols, low: C.Lowerer, f: Any) -> FsmC:
        from macoplanner.ir_schema import expr as X

        names: list[str] = []
        for t in f.transitions:
            for n in (*t.sources, t.target):
                if n not in names:
                    names.append(n)
        if f.initial and f.initial not in names:
            names.insert(0, f.initial)
        conds = []
        dep: set[int] = set()
        for n in names:
            if n not in sym.modes:
                self.error("E023", f"FSM {f.name} refers to '{n}', which is not a mode", f.span)
                conds.append(self.cond(C.FALSE))
                continue
            conds.append(self.cond(sym.modes[n]))
            dep |= C.deps(sym.modes[n])
        trans = []
        for t in f.transitions:
            if any(n not in sym.modes for n in (*t.sources, t.target)):
                continue
            trig = self.patterns.index(t.trigger) if t.trigger is not None else None
            guard = None
            if t.guard is not None:
                try:
                    guard = self.cond(low.lower(t.guard))
                except C.LowerError as e:
                    self.lower_error(e, t.span)
            text = (f"{', '.join(t.sources)} -> {t.target} on "
                    f"{X.pattern_text(t.trigger) if t.trigger is not None else 'auto'}")
            gtext = X.to_text(t.guard) if t.guard is not None else None
            if gtext:
                text += f" when {gtext}"
            trans.append(TransC(tuple(names.index(n) for n in t.sources), names.index(t.target),
                                trig, guard, gtext, text, source_of(t) or source_of(f)))
        return FsmC(f.name, tuple(names), tuple(conds), tuple(trans), f.initial,
                    frozenset(dep), source_of(f))

    def limits(self, sym: Symbols) -> list[LimitC]:
        out: list[LimitC] = []
        for i, s in enumerate(sym.slots):
            if s.type == "number" and s.range is not None:
                text = (f"{s.name}: [{fmt_number(s.range[0])}, {fmt_number(s.range[1])}]"
                        + (f" {s.unit}" if s.unit else ""))
                out.append(LimitC(s.name, "range", i, s.range[0], s.range[1], text, s.source))
        for c in self.device.controls:
            info = sym.controls[c.name]
            if c.range is None or info.slot is None or c.name == sym.slots[info.slot].name:
                continue
            unit = sym.slots[info.slot].unit
            try:
                lo = self.units.convert(c.range[0], c.unit or unit, unit)
                hi = self.units.convert(c.range[1], c.unit or unit, unit)
            except ValueError as e:
                self.error("E014", str(e), c.span)
                continue
            if sym.slots[info.slot].range == (lo, hi):
                continue
            text = (f"{c.name}: [{fmt_number(c.range[0])}, {fmt_number(c.range[1])}]"
                    + (f" {c.unit}" if c.unit else ""))
            out.append(LimitC(c.name, "range", info.slot, lo, hi, text, source_of(c)))
        for p in self.device.parameters:
            slot = sym.param_targets.get(p.name)
            if slot is None:
                if p.applies_to is not None:
                    self.error("E010", f"parameter {p.name} is for '{p.applies_to}', which is "
                               "not a variable or a control with a setting", p.span)
                continue
            unit = sym.slots[slot].unit
            punit = p.unit or unit
            try:
                tol = (self.units.convert_delta(p.tolerance.value, p.tolerance.unit or punit,
                                                punit) if p.tolerance is not None else 0.0)
                lo = self.units.convert(p.interval[0] - tol, punit, unit)
                hi = self.units.convert(p.interval[1] + tol, punit, unit)
            except ValueError as e:
                self.error("E014", str(e), p.span)
                continue
            text = (f"parameter {p.name}: [{fmt_number(p.interval[0])}, "
                    f"{fmt_number(p.interval[1])}]" + (f" {p.unit}" if p.unit else ""))
            if p.tolerance is not None:
                text += f" tolerance {fmt_number(p.tolerance.value)}" + (
                    f" {p.tolerance.unit}" if p.tolerance.unit else "")
            out.append(LimitC(p.name, "parameter", slot, min(lo, hi), max(lo, hi), text,
                              source_of(p)))
        return out

    # -- code generation
    def generate(self, sym: Symbols, fsms: list[FsmC], atoms: list[AtomC]) -> bytes:
        lines = ["# generated by macoplanner.compiler.semantics.compiled"]
        lines += C.function_sources(self.conds, self.values, False)
        body = ["def label(s, A):", "    b = 0"]
        for k, a in enumerate(atoms):
            src = (C.python_source(("pat", a.cond)) if a.kind == "action"
                   else C.python_source(self.conds[a.cond]))
            body.append(f"    if {src}:\n        b |= {1 << k}")
        body.append("    return b")
        lines.append("\n".join(body))
        from macoplanner.compiler.semantics.effectcode import source as effect_source

        limited = frozenset(lim.slot for lim in self.limit_list)
        for k, au in enumerate(self.autos):
            src = effect_source(f"ax{k}", [(e.slot, e.op, e.value,
                                            self.conds[e.when] if e.when is not None else None)
                                           for e in au.effects], limited)
            if src is not None:
                lines.append(src)
        body = ["def first_auto(s, i):", "    A = (0, None, None)"]
        for k, au in enumerate(self.autos):
            body.append(f"    if i <= {k} and {C.python_source(self.conds[au.when])}:")
            body.append(f"        return {k}")
        body.append("    return -1")
        lines.append("\n".join(body))
        for j, f in enumerate(fsms):
            body = [f"def mode{j}(s, A):", "    m = -1"]
            for k, ci in enumerate(f.mode_conds):
                body.append(f"    if {C.python_source(self.conds[ci])}:")
                if k:
                    body.append("        if m != -1:\n            return -2")
                body.append(f"        m = {k}")
            body.append("    return m")
            lines.append("\n".join(body))
        source = "\n\n".join(lines) + "\n"
        return marshal.dumps(compile(source, f"<checker:{self.device.name}>", "exec"))


def _quantity_units(device: M.Device) -> set[str | None]:
    """Every unit written anywhere in the device (conditions, effects, rules, tests)."""
    from macoplanner.ir_schema import expr as X
    from macoplanner.ir_schema.walk import nodes

    return {o.unit for o in nodes(device) if isinstance(o, X.Quantity)}


def definitions(device: M.Device) -> tuple[Symbols, bool]:
    """The device's symbols with its modes and LEDs lowered (nothing else compiled), and
    whether they all lowered without error: lint decides mode questions on these."""
    c = _Compiler(device)
    sym = c.symbols()
    return sym, not c.diags


def compile_device(device: M.Device) -> CompiledDevice:
    """Compile one IR device; raises `CompileError` with diagnostics if names or types do not
    resolve (lint reports the same problems, with more context)."""
    return _Compiler(device).compile()


__all__ = ["CompileError", "CompiledDevice", "compile_device", "pattern_key"]
