"""Plans for `macoplanner fuzz`: the manual's own procedures, then mutations of them.

Seeds are the plans the spec itself vouches for: every procedure instantiated from the state
of each test that runs it (and from its precondition state, found as lint finds it), every
test's own steps from its `given` state, and the empty plan. A generated plan is a seed put
through a few mutations: drop, swap, duplicate or insert a step (inserted steps come from the
device's action vocabulary), change a step's value (another position, a boundary number, a
wait around a threshold), change a variable of the initial state (another enum value, a
flipped boolean, a number on either side of a constant the spec compares it with), truncate,
or splice two plans. Numbers come from the spec's own thresholds, so that comparisons land
on both sides of them.

Everything is drawn from one `random.Random`, so a seed fixes the sequence of plans.
"""

from __future__ import annotations

import copy
import random
from collections.abc import Iterator
from typing import Any

from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.values import fmt_number
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema import units as U

Plan = dict[str, Any]
Step = dict[str, Any]

BASE_WAITS = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 10.0, 15.0, 20.0, 30.0, 60.0, 120.0)
TIME = "[time]"


class Generator:
    """Seeds, vocabulary and mutations for one device."""

    def __init__(self, device: M.Device, cd: CompiledDevice, rng: random.Random) -> None:
        self.device = device
        self.cd = cd
        self.rng = rng
        self.linked = LinkedDevice(cd)
        self.vars = {s.name: s for s in cd.symbols.slots}
        self.aliases: dict[str, list[str]] = {}
        for c in cd.symbols.controls.values():
            if c.slot is not None and not c.shows and c.name != cd.symbols.slots[c.slot].name:
                self.aliases.setdefault(cd.symbols.slots[c.slot].name, []).append(c.name)
        self.constants = _constants(device, self.vars)
        self.waits = self._waits()
        self.verifies = self._verifies()
        self.vocabulary = self._vocabulary()
        self.seeds = self._seeds()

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

    def _angles(self, c: Any) -> list[float]:
        """Angles turned on a positional control with a `rotation` range (no setting)."""
        ir = next((x for x in self.device.controls if x.name == c.name), None)
        if ir is None or ir.geometry.rotation is None:
            return []
        lo, hi = ir.geometry.rotation
        return sorted({float(lo), float(hi), (lo + hi) / 2.0})

    def rotate_values(self, c: Any) -> list[float]:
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

    def _rotate(self, c: Any, v: float) -> Step:
        step: Step = {"action": "rotate", "target": c.name, "value": v}
        unit = c.value_unit(self.cd.symbols.slots)
        if unit is not None:
            step["unit"] = unit
        return step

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
            if not states:
                space = space or StateSpace(self.cd.symbols)
                found = minimal_state(self.cd, space, proc.pre)
                if found is not None:
                    states.append({self.cd.symbols.slots[i].name: _doc(v, self.cd.symbols
                                                                       .slots[i].unit)
                                   for i, v in found[1].items()})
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
        return {"device": self.device.name, "initial_state": dict(initial),
                "steps": list(steps)}

    def step_of(self, a: Any) -> Step:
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

    # -------------------------------------------------------------- generation

    def plans(self) -> Iterator[Plan]:
        """An endless stream of plans: each a seed mutated 0 to 4 times (now and then a plan
        drawn from the vocabulary alone)."""
        rng = self.rng
        while True:
            if rng.random() < 0.1:
                base = self.plan(self.random_state(), [rng.choice(self.vocabulary)
                                                       for _ in range(rng.randint(0, 8))])
            else:
                base = copy.deepcopy(rng.choice(self.seeds))
            for _ in range(rng.choice((0, 1, 1, 2, 2, 3, 4))):
                base = self.mutate(base)
            if rng.random() < 0.02:
                base = self.invalid(base)
            yield base

    def random_state(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for _ in range(self.rng.randint(0, 3)):
            name, value = self.state_change()
            out[name] = value
        return out

    def state_change(self) -> tuple[str, Any]:
        """A variable (now and then named by a control bound to it) and a value for it."""
        rng = self.rng
        info = rng.choice(self.cd.symbols.slots)
        name = info.name
        aliases = self.aliases.get(name)
        if aliases and rng.random() < 0.2:
            name = rng.choice(aliases)
        if info.type == "enum":
            return name, rng.choice(info.values)
        if info.type == "bool":
            return name, rng.random() < 0.5
        v = rng.choice(self.numbers(info.name))
        return name, _doc(v, info.unit) if rng.random() < 0.3 else v

    def invalid(self, plan: Plan) -> Plan:
        """A mistake either verifier must refuse as input (E103-E105 in the checker)."""
        rng = self.rng
        sym = self.cd.symbols
        steps: list[Step] = plan["steps"]
        kind = rng.choice(("control", "position", "range", "unit"))
        if kind == "control":
            steps.insert(rng.randint(0, len(steps)), {"action": "press", "target": "NO_SUCH"})
        elif kind == "position":
            toggles = [c for c in sym.controls.values() if "toggle" in c.actions]
            if toggles:
                c = rng.choice(toggles)
                steps.insert(rng.randint(0, len(steps)),
                             {"action": "toggle", "target": c.name, "value": "NO_SUCH"})
        elif kind == "range":
            nums = [s for s in sym.slots if s.type == "number" and s.range is not None]
            if nums:
                s = rng.choice(nums)
                plan["initial_state"][s.name] = s.range[1] + 1.0
        else:
            toggles = [c for c in sym.controls.values() if "toggle" in c.actions]
            if toggles:
                c = rng.choice(toggles)
                pos = c.positions or (sym.slots[c.slot].values if c.slot is not None else ())
                if pos:
                    steps.insert(rng.randint(0, len(steps)), {
                        "action": "toggle", "target": c.name, "value": pos[0], "unit": "s"})
        return plan

    def mutate(self, plan: Plan) -> Plan:
        rng = self.rng
        steps: list[Step] = plan["steps"]
        kind = rng.choice(("drop", "swap", "duplicate", "insert", "insert", "value", "state",
                           "state", "truncate", "splice", "append"))
        if kind == "state":
            name, value = self.state_change()
            plan["initial_state"][name] = value
        elif kind in ("insert", "append") or not steps:
            i = len(steps) if kind == "append" else rng.randint(0, len(steps))
            steps.insert(i, copy.deepcopy(rng.choice(self.vocabulary)))
        elif kind == "drop":
            steps.pop(rng.randrange(len(steps)))
        elif kind == "swap":
            i, j = rng.randrange(len(steps)), rng.randrange(len(steps))
            steps[i], steps[j] = steps[j], steps[i]
        elif kind == "duplicate":
            i = rng.randrange(len(steps))
            steps.insert(i, copy.deepcopy(steps[i]))
        elif kind == "truncate":
            del steps[rng.randint(0, len(steps)):]
        elif kind == "splice":
            other = rng.choice(self.seeds)["steps"]
            cut = rng.randint(0, len(steps))
            steps[cut:] = copy.deepcopy(other[rng.randint(0, len(other)):])
        else:
            i = rng.randrange(len(steps))
            steps[i] = self.revalue(steps[i])
        return plan

    def revalue(self, step: Step) -> Step:
        """The same primitive on the same control with another value."""
        rng = self.rng
        if step["action"] == "wait":
            return {"action": "wait", "seconds": rng.choice(self.waits)}
        if step["action"] == "verify":
            return {"action": "verify", "condition": rng.choice(self.verifies)}
        same = [s for s in self.vocabulary if s["action"] == step["action"]
                and s.get("target") == step.get("target")]
        return copy.deepcopy(rng.choice(same)) if same else step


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

    def visit(obj: Any) -> None:
        if isinstance(obj, X.Cmp):
            for a, b in ((obj.left, obj.right), (obj.right, obj.left)):
                var, c = var_of(a), const_of(b)
                if var is not None and c is not None:
                    try:
                        out.setdefault(var, set()).add(
                            U.convert(c[0], c[1] or vars[var].unit, vars[var].unit)
                            if c[1] and vars[var].unit else float(c[0]))
                    except U.UnitError:
                        continue
        if isinstance(obj, tuple | list):
            for v in obj:
                visit(v)
        elif isinstance(obj, dict):
            for v in obj.values():
                visit(v)
        elif hasattr(type(obj), "model_fields"):
            for name in type(obj).model_fields:
                visit(getattr(obj, name))

    visit(device)
    from macoplanner.ir_schema import ltlf

    for r in device.rules:  # a formula is no pydantic model: visit its typed atoms
        visit(list(ltlf.atom_exprs(r.formula).values()))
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
