"""What `macoplanner fuzz` builds its plans from: the manual's own procedures and one
device's vocabulary of steps and start-state values (`fuzz_strategies` draws from it).

Seeds are the plans the spec itself vouches for: every procedure instantiated from the state
of each test that runs it and from its precondition state (found as lint finds it), every
test's own steps from its `given` state, and the empty plan. The vocabulary holds every step
form the device accepts (each primitive on each control; positions by name; knob values from
the variable's range, just outside it, and the numbers patterns name; waits around the timer
thresholds; the verify conditions the spec uses) and every start-state form (a variable or a
control bound to it, an LED observation; numbers as plain numbers or quantities with a unit).
Numbers come from the spec's own thresholds, so that comparisons land on both sides of them.
Deliberate mistakes that both verifiers must refuse as input are kept apart (`invalid_*`).
"""

from __future__ import annotations

import contextlib
from typing import Any

from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.compiler.semantics.symtab import ControlInfo
from macoplanner.compiler.semantics.values import fmt_number
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema import units as U
from macoplanner.ir_schema.walk import nodes

Plan = dict[str, Any]
Step = dict[str, Any]

BASE_WAITS = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 10.0, 15.0, 20.0, 30.0, 60.0, 120.0)
TIME = "[time]"
#: A threshold, just below and just above it: a comparison's both sides and its edge.
BOUNDARY_DELTAS = (0.0, -0.01, 0.01, -1.0, 1.0)
NO_SUCH = "NO_SUCH"


class PlanSpace:
    """Seeds, step vocabulary and start-state values for one device."""

    def __init__(self, device: M.Device, cd: CompiledDevice) -> None:
        self.device = device
        self.cd = cd
        self.linked = LinkedDevice(cd)
        self.vars = {s.name: s for s in cd.symbols.slots}
        self.aliases: dict[str, list[str]] = {}
        for c in cd.symbols.controls.values():
            if (c.slot is not None and not K.of(c.kind).lamp
                    and c.name != cd.symbols.slots[c.slot].name):
                self.aliases.setdefault(cd.symbols.slots[c.slot].name, []).append(c.name)
        self.constants = _constants(device, self.vars)
        self.waits = self._waits()
        self.verifies = self._verifies()
        self.vocabulary = self._vocabulary()
        self.alternatives = self._alternatives()
        self.settings = self._settings()
        self.seeds = self._seeds()
        self.invalid_steps, self.invalid_settings = self._invalid()
        self.emergency = self._emergency()
        self.positional = [s for s in self.vocabulary if self.angle_forms(s)]
        self.facts = self._facts()
        self.timer_values, self.boundary_waits = self._boundaries()

    # -------------------------------------------------------------- numbers

    def numbers(self, var: str) -> list[float]:
        """Values worth trying for a number variable, inside its range."""
        info = self.vars[var]
        lo, hi = info.range if info.range is not None else (None, None)
        pool = {float(self.cd.defaults[self.cd.symbols.slot_index[var]])}
        for c in self.constants.get(var, ()):
            pool.update((c, c - 1.0, c + 1.0, c - 0.5, c + 0.5))
        if lo is not None and hi is not None:
            pool.update((lo, hi, (lo + hi) / 2))
        return sorted(v for v in pool if (lo is None or v >= lo) and (hi is None or v <= hi))

    def _waits(self) -> list[float]:
        out = set(BASE_WAITS)
        for var, cs in self.constants.items():
            unit = self.vars[var].unit
            if unit is None or not _is_time(unit):
                continue
            for c in cs:
                s = U.convert(c, unit, "s")
                if 0 <= s <= 1e6:
                    out.update((s, s + 1.0, max(0.0, s - 1.0)))
        return sorted(out)

    # -------------------------------------------------------------- vocabulary

    def _verifies(self) -> list[str]:
        out: dict[str, None] = {}
        d = self.device
        calls = [st.action for p in d.procedures for st in p.steps]
        calls += [c for t in d.tests for c in t.steps]
        for c in calls:
            if c.primitive == "verify" and c.condition is not None:
                out[X.to_text(c.condition)] = None
        for c in d.controls:
            if K.of(c.kind).lamp:
                out[f"{c.name} == ON"] = None
                out[f"{c.name} == OFF"] = None
        for m in d.modes:
            out[m.name] = None
        for s in self.cd.symbols.slots:
            if s.type == "enum":
                out.update((f"{s.name} == {v}", None) for v in s.values)
            elif s.type == "bool":
                out[s.name] = None
        for a in self.cd.atoms:
            if a.kind == "state":
                out[a.text] = None
        return list(out)

    def timers(self) -> list[str]:
        """The number variables counted in time units: what waits advance."""
        return [n for n, s in self.vars.items()
                if s.type == "number" and s.unit is not None and _is_time(s.unit)]

    def _vocabulary(self) -> list[Step]:
        sym = self.cd.symbols
        out: list[Step] = [{"action": "wait", "seconds": w} for w in self.waits]
        out += [{"action": "verify", "condition": c} for c in self.verifies]
        for c in sym.controls.values():
            out.append({"action": "move_to", "target": c.name})
            if "press" in c.actions:
                out.append({"action": "press", "target": c.name})
            positions = c.positions or (sym.slots[c.slot].values if c.slot is not None else ())
            if "toggle" in c.actions:
                out += [{"action": "toggle", "target": c.name, "value": p} for p in positions]
            if "rotate" in c.actions:
                if positions:
                    out += [{"action": "rotate", "target": c.name, "value": p}
                            for p in positions]
                    out += [self._rotate(c, v) for v in self._angles(c)]
                else:
                    out += [self._rotate(c, v) for v in self.rotate_values(c)]
        return out

    def _angles(self, c: ControlInfo) -> list[float]:
        """The angle forms of a positional control's steps: each detent's angle (the same act
        as naming the position), the edges of each detent, midway between two detents, and
        just past the rotation range."""
        if not c.angles or c.angle_range is None:
            return []
        at = sorted(a for _, a in c.angles)
        pool = {a + d for a in at for d in (0.0, c.detent, -c.detent)}
        pool.update((a + b) / 2.0 for a, b in zip(at, at[1:], strict=False))
        lo, hi = c.angle_range
        pool.update((lo - 1.0, hi + 1.0))
        return sorted(pool)

    def rotate_values(self, c: ControlInfo) -> list[float]:
        """Numbers for a knob (in its value unit): its variable's values, its range and just
        outside it, and the values of the numeric patterns that name it."""
        sym = self.cd.symbols
        unit = c.value_unit(sym.slots)
        pool: set[float] = set()
        if c.slot is not None and sym.slots[c.slot].type == "number":
            pool.update(self.numbers(sym.slots[c.slot].name))
        if c.range is not None:
            lo = self.cd.units.convert(c.range[0], c.unit or unit, unit)
            hi = self.cd.units.convert(c.range[1], c.unit or unit, unit)
            pool.update((lo, hi, lo - 1.0, hi + 1.0, (lo + hi) / 2))
        for prim, tk, tv, vk, vv in self.cd.patterns.keys:
            if prim == "rotate" and vk == "num" and (tk != "name" or tv == c.name):
                try:
                    pool.add(self.cd.units.convert(vv[0], vv[1], unit))
                except ValueError:
                    continue
        return sorted(pool) or [0.0]

    def _rotate(self, c: ControlInfo, v: float) -> Step:
        step: Step = {"action": "rotate", "target": c.name, "value": v}
        unit = c.value_unit(self.cd.symbols.slots)
        if unit is not None:
            step["unit"] = unit
        return step

    def forms(self, step: Step) -> list[Step]:
        """The same rotate written the other ways plan.json allows: a quantity string
        ("25 Hz"), a bare number in the control's own unit, an integer where it is one."""
        v, unit = step.get("value"), step.get("unit")
        if step["action"] != "rotate" or isinstance(v, str | bool) or v is None:
            return []
        c = self.cd.symbols.controls[step["target"]]
        out: list[Step] = []
        base = {"action": "rotate", "target": c.name}
        if unit is not None:
            out.append({**base, "value": f"{fmt_number(float(v))} {unit}"})
            own = c.unit or c.value_unit(self.cd.symbols.slots)
            if own is not None:
                with contextlib.suppress(ValueError):
                    out.append({**base, "value": self.cd.units.convert(float(v), unit, own)})
        else:
            out.append({**base, "value": fmt_number(float(v))})
        if float(v).is_integer():
            out.append({**step, "value": int(v)})
        return out

    def _alternatives(self) -> dict[tuple[str, str | None], list[Step]]:
        """For each (primitive, target): the vocabulary's steps a changed value picks from."""
        out: dict[tuple[str, str | None], list[Step]] = {}
        for s in self.vocabulary:
            out.setdefault((s["action"], s.get("target")), []).append(s)
        return out

    def _settings(self) -> list[tuple[list[str], list[Any]]]:
        """Start-state entries: (names that set it, values in every accepted form). A
        variable is named by itself or a control bound to it; an LED is an observation."""
        out: list[tuple[list[str], list[Any]]] = []
        for info in self.cd.symbols.slots:
            names = [info.name, *self.aliases.get(info.name, ())]
            if info.type == "enum":
                values: list[Any] = list(info.values)
            elif info.type == "bool":
                values = [False, True]
            else:
                values = []
                for v in self.numbers(info.name):
                    values.append(v)
                    if info.unit is not None:
                        values.append(_doc(v, info.unit))
                    if v.is_integer():
                        values.append(int(v))
            out.append((names, values))
        for c in self.cd.symbols.controls.values():
            if K.of(c.kind).lamp:
                out.append(([c.name], ["ON", "OFF", True, False]))
        return out

    def _invalid(self) -> tuple[list[Step], list[tuple[str, Any]]]:
        """Mistakes either verifier must refuse as input (E103-E105 in the checker): an
        unknown control, a position that is not one, a number or a unit where a position is
        due, a knob value that is no number; an unknown name, value or type in the state."""
        sym = self.cd.symbols
        steps: list[Step] = [{"action": "press", "target": NO_SUCH}]
        for c in sym.controls.values():
            positions = c.positions or (sym.slots[c.slot].values if c.slot is not None else ())
            if "toggle" in c.actions:
                steps.append({"action": "toggle", "target": c.name, "value": NO_SUCH})
                steps.append({"action": "toggle", "target": c.name, "value": 1})
                if positions:
                    steps.append({"action": "toggle", "target": c.name,
                                  "value": positions[0], "unit": "s"})
            if "rotate" in c.actions and not positions:
                steps.append({"action": "rotate", "target": c.name, "value": NO_SUCH})
        states: list[tuple[str, Any]] = [(NO_SUCH, 0)]
        for s in sym.slots:
            if s.type == "number":
                states.append((s.name, NO_SUCH))
                if s.range is not None:
                    states.append((s.name, s.range[1] + 1.0))
            else:
                states.append((s.name, NO_SUCH if s.type == "enum" else 1))
        return steps, states

    # -------------------------------------------------------------- mutation material

    def angle_forms(self, step: Step) -> list[Step]:
        """See the module function `angle_forms`."""
        return angle_forms(self.cd, step)

    def _emergency(self) -> list[Step]:
        """Steps only an emergency permits: those matching an action declared `only when C`,
        and every step on an emergency-stop control (pressing it, turning it to release)."""
        out: dict[str, Step] = {}
        owned = [a.pattern for a in self.device.actions if a.only_when]
        for step in self.vocabulary:
            c = self.cd.symbols.controls.get(step.get("target") or "")
            if step["action"] == "move_to" or c is None:
                continue
            if K.of(c.kind).emergency or any(_matches(p, step, c) for p in owned):
                out[repr(sorted(step.items()))] = step
        for a in self.device.actions:  # a pattern with its own value (rotate(ESTOP, 45 deg))
            p = a.pattern
            if (isinstance(p.target, X.TargetName) and isinstance(p.value, X.Quantity)
                    and p.primitive == "rotate" and p.target.name in self.cd.symbols.controls):
                c = self.cd.symbols.controls[p.target.name]
                if K.of(c.kind).emergency or a.only_when:
                    step = {"action": "rotate", "target": c.name, "value": p.value.value}
                    if p.value.unit is not None:
                        step["unit"] = p.value.unit
                    out[repr(sorted(step.items()))] = step
        return list(out.values())

    def _facts(self) -> list[tuple[str, list[Any]]]:
        """(fact, values) of the facts the safety argument rests on: those declared
        `= unknown`, and every boolean an action's `requires`, a safety clause (`only when`
        included), an FSM guard or a rule reads. A mutation flips, sets or leaves them out."""
        from macoplanner.compiler.semantics.facts import permissive

        names = [s.name for s in self.device.states if s.unknown_default]
        names += [n for n in permissive(self.device) if n in self.vars and n not in names]
        out: list[tuple[str, list[Any]]] = []
        for n in names:
            info = self.vars[n]
            values: list[Any] = ([False, True] if info.type == "bool" else list(info.values)
                                 if info.type == "enum" else list(self.numbers(n)))
            if values:
                out.append((n, values))
        return out

    def _boundaries(self) -> tuple[list[tuple[str, Any]], list[float]]:
        """Timer values exactly at, just below and just above every threshold the spec
        compares a time variable with (start values, as quantities), and waits at those
        thresholds and at every `within N s` bound (waits)."""
        starts: dict[tuple[str, Any], None] = {}
        waits: dict[float, None] = {}
        for var in self.timers():
            info = self.vars[var]
            lo, hi = info.range if info.range is not None else (0.0, None)
            for c in sorted(self.constants.get(var, ())):
                for d in BOUNDARY_DELTAS:
                    v = c + d
                    if lo <= v and (hi is None or v <= hi):
                        starts[(var, _doc(v, info.unit))] = None
                    with contextlib.suppress(U.UnitError):
                        s = U.convert(v, info.unit, "s")
                        if 0 <= s <= 1e6:
                            waits[s] = None
        for r in self.device.rules:
            if r.within is not None:
                with contextlib.suppress(U.UnitError):
                    n = U.convert(r.within.value, r.within.unit or "s", "s")
                    waits.update((n + d, None) for d in BOUNDARY_DELTAS if n + d >= 0)
        return list(starts), list(waits)

    # -------------------------------------------------------------- seeds

    def _seeds(self) -> list[Plan]:
        from macoplanner.compiler.lint.semantic_procedures import minimal_state
        from macoplanner.compiler.lint.semantic_z3 import StateSpace
        from macoplanner.compiler.semantics.abstraction import abstract
        from macoplanner.compiler.semantics.abstraction import given_document as given
        from macoplanner.compiler.semantics.plans import InputError, normalize_call
        from macoplanner.compiler.semantics.procedures import instantiate
        from macoplanner.compiler.semantics.rollout import SpecModelError

        d = self.device
        out: list[Plan] = [self.plan({}, [])]
        space: StateSpace | None = None
        for proc in d.procedures:
            states = [given(t) for t in d.tests if t.run == proc.name]
            space = space or StateSpace(self.cd.symbols)
            found = minimal_state(self.cd, space, proc.pre)
            if found is not None:
                pre = {self.cd.symbols.slots[i].name: _doc(v, self.cd.symbols.slots[i].unit)
                       for i, v in found[1].items()}
                if pre not in states:
                    states.append(pre)
            for g in states:
                try:
                    x0 = abstract(self.cd, g)
                    acts = instantiate(self.linked, d, proc.name, list(x0.values)).actions
                except (InputError, SpecModelError, KeyError):
                    continue
                out.append(self.plan(g, [self.step_of(a) for a in acts]))
        for t in d.tests:
            if t.run is not None:
                continue
            try:
                acts = [normalize_call(self.linked, c) for c in t.steps]
            except InputError:
                continue
            out.append(self.plan(given(t), [self.step_of(a) for a in acts]))
        return out

    def plan(self, initial: dict[str, Any], steps: list[Step]) -> Plan:
        """A plan; facts declared `= unknown` that `initial` leaves out are confirmed (at the
        value that permits, so the steps that need them are explored): the reference cannot
        read a plan that leaves one unknown."""
        state = dict(initial)
        for s in self.device.states:
            if s.unknown_default and s.name not in state:
                state[s.name] = (not self.cd.restrictive.get(s.name, False) if s.type == "bool"
                                 else s.values[0] if s.type == "enum"
                                 else (s.range[0] if s.range else 0))
        return {"device": self.device.name, "initial_state": state, "steps": list(steps)}

    def step_of(self, a: Action) -> Step:
        """A normalized checker action as a plan.json step."""
        if a.primitive == "verify":
            return {"action": "verify", "condition": a.condition}
        if a.primitive == "wait":
            return {"action": "wait", "seconds": a.seconds}
        step: Step = {"action": a.primitive, "target": a.target}
        if a.value is not None:
            if isinstance(a.value, float):
                return self._rotate(self.cd.symbols.controls[a.target], a.value)
            step["value"] = a.value
        return step

def angle_forms(cd: CompiledDevice, step: Step) -> list[Step]:
    """A step that sets a positional control with declared angles to a position by name,
    written as a rotate by an angle: first the position's own detent angle (the same act:
    the detent check holds the verdicts equal), then angles inside its detent's tolerance,
    between it and each neighbour, and just past the rotation range (a violation)."""
    c = cd.symbols.controls.get(step.get("target") or "")
    value = step.get("value")
    if (step["action"] not in ("toggle", "rotate") or c is None or not c.angles
            or c.angle_range is None or "rotate" not in c.actions
            or not isinstance(value, str) or step.get("unit") is not None):
        return []
    at = dict(c.angles).get(value)
    if at is None:
        return []
    pool = [at] + ([at - c.detent, at + c.detent, at - c.detent / 2, at + c.detent / 2]
                   if c.detent > 0 else [])
    pool += [(at + b) / 2 for _, b in c.angles if b != at]
    pool += [at + c.detent + 0.5, at - c.detent - 0.5]  # just outside this detent
    pool += [c.angle_range[0] - 1.0, c.angle_range[1] + 1.0]
    out: list[Step] = []
    for a in dict.fromkeys(pool):
        rot: Step = {"action": "rotate", "target": c.name, "value": a}
        if c.rot_unit is not None:
            rot["unit"] = c.rot_unit
        out.append(rot)
    return out


def _matches(p: X.Pattern, step: Step, c: ControlInfo) -> bool:
    """Whether a vocabulary step on control `c` falls under an action pattern: the same
    primitive (toggling and rotating to a position are one setting), the target by name, by
    kind or any, the value by position or any (a numeric value: any rotate of the control)."""
    setting = {"toggle", "rotate"}
    if p.primitive != step["action"] and not {p.primitive, step["action"]} <= setting:
        return False
    t = p.target
    if isinstance(t, X.TargetName) and t.name != c.name or \
            isinstance(t, X.TargetKind) and t.control_kind != c.kind:
        return False
    return not isinstance(p.value, X.Ref) or step.get("value") == p.value.name


def _doc(v: Any, unit: str | None) -> Any:
    if isinstance(v, float) and unit is not None:
        return f"{fmt_number(v)} {unit}"
    return v


def _is_time(unit: str) -> bool:
    try:
        return U.dimension(unit) == TIME
    except U.UnitError:
        return False


def _constants(device: M.Device, vars: dict[str, Any]) -> dict[str, set[float]]:
    """Every number the spec compares a number variable with, in the variable's unit."""
    from macoplanner.compiler.symbols import control_var

    owner = {c.name: control_var(c) for c in device.controls}
    params = {p.name: p for p in device.parameters}
    out: dict[str, set[float]] = {}

    def var_of(o: Any) -> str | None:
        if not isinstance(o, X.Ref):
            return None
        name = owner.get(o.name, o.name)
        return name if name in vars and vars[name].type == "number" else None

    def const_of(o: Any) -> tuple[float, str | None] | None:
        if isinstance(o, X.Quantity):
            return o.value, o.unit
        if isinstance(o, X.Ref) and o.name in params and params[o.name].nominal is not None:
            n = params[o.name].nominal
            return n.value, n.unit or params[o.name].unit
        return None

    for obj in nodes(device):  # every comparison, rule atoms included
        if not isinstance(obj, X.Cmp):
            continue
        for a, b in ((obj.left, obj.right), (obj.right, obj.left)):
            var, c = var_of(a), const_of(b)
            if var is not None and c is not None:
                try:
                    out.setdefault(var, set()).add(
                        U.convert(c[0], c[1] or vars[var].unit, vars[var].unit)
                        if c[1] and vars[var].unit else float(c[0]))
                except U.UnitError:
                    continue
    for p in device.parameters:
        var = owner.get(p.applies_to or "", p.applies_to)
        if var in vars and vars[var].type == "number":
            unit = vars[var].unit
            tol = p.tolerance.value if p.tolerance is not None else 0.0
            for bound in (p.interval[0] - tol, p.interval[1] + tol):
                try:
                    out.setdefault(var, set()).add(U.convert(bound, p.unit or unit, unit)
                                                   if p.unit and unit else bound)
                except U.UnitError:
                    continue
    return out
