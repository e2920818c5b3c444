"""Declarations: state variables, controls and parameters, with their domains.

A domain that is empty or inverted (E015), a default outside it (E016), a unit pint does not
know or of the wrong dimension (E014), a control whose declaration or binding does not fit its
kind (E019, E018): each of these would make every later check and the rollout guess.
"""

from __future__ import annotations

from macoplanner.compiler.lint.context import Lint
from macoplanner.compiler.lint.types import Types
from macoplanner.compiler.semantics.types import VType
from macoplanner.compiler.semantics.types import article as _a
from macoplanner.compiler.semantics.types import listing as _list
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema import units as U

# Geometry attributes and the dimension their unit must have (a reference unit of it).
_GEOMETRY_UNITS = (("stroke", "mm"), ("travel", "mm"), ("force", "N"))


def check_declarations(lint: Lint, types: Types) -> None:
    for s in lint.device.states:
        _state(lint, types, s)
    for c in lint.device.controls:
        _control(lint, types, c)
    for p in lint.device.parameters:
        _parameter(lint, types, p)


def _interval(lint: Lint, item: M.Item, rng: tuple[float, float] | None, what: str) -> bool:
    if rng is None or rng[0] <= rng[1]:
        return True
    lint.report("E015", lint.at(item, "range"), f"the range of {what} is inverted: "
                f"[{X.fmt_number(rng[0])}, {X.fmt_number(rng[1])}]",
                "write the lower bound first")
    return False


def _unit_decl(lint: Lint, item: M.Item, unit: str | None, role: str,
               dimension_of: str | None = None, what: str = "") -> bool:
    """A declared unit: known to pint, and of the dimension of `dimension_of` if given."""
    if unit is None:
        return True
    where = lint.at(item, role)
    if not U.is_unit(unit):
        lint.report("E014", where, f"unknown unit '{unit}'",
                    "units are pint units: s, min, h, mm, deg, degC, Hz, rpm, N, V, mW, %")
        return False
    if dimension_of is not None and not U.same_dimension(unit, dimension_of):
        lint.report("E014", where, f"{what} is in {unit} ({U.dimension(unit)}), expected a unit "
                    f"like {dimension_of} ({U.dimension(dimension_of)})")
        return False
    return True


def _duplicates(lint: Lint, item: M.Item, values: tuple[str, ...], field: str,
                what: str) -> None:
    seen: set[str] = set()
    for i, v in enumerate(values):
        if v in seen:
            lint.report("E011", lint.at(item, f"{field}.{i}"),
                        f"'{v}' is listed twice in {what}")
        seen.add(v)


# ------------------------------------------------------------------ states


def _state(lint: Lint, types: Types, s: M.StateVar) -> None:
    _duplicates(lint, s, s.values, "values", f"the values of {s.name}")
    unit_ok = _unit_decl(lint, s, s.unit, "unit")
    range_ok = _interval(lint, s, s.range, s.name)
    d = s.default
    if d is None:
        return
    t = VType(s.type, s.values, s.unit if unit_ok else None,
              s.range if range_ok else None, s.name)
    if s.type == "enum" and isinstance(d, X.Ref) and d.name not in s.values:
        lint.report("E016", d.span, f"the default '{d.name}' is not a value of {s.name}",
                    lint.suggest(d.name, s.values) or f"the values are {_list(s.values)}")
        return
    if s.type == "number" and isinstance(d, X.Quantity) and not unit_ok:
        return
    types.fits(t, d, value_code="E016", check_range=True)


# ------------------------------------------------------------------ controls


def _control(lint: Lint, types: Types, c: M.Control) -> None:
    kind_ok = c.kind in K.KINDS
    if not kind_ok:
        lint.report("E010", lint.at(c, "kind"),
                    f"unknown control kind '{c.kind}'",
                    lint.suggest(c.kind, K.KINDS)
                    or f"the kinds are {_list(list(K.KINDS))}")
    _duplicates(lint, c, c.positions, "positions", f"the positions of {c.name}")
    _unit_decl(lint, c, c.unit, "unit")
    _interval(lint, c, c.range, c.name)
    if kind_ok:
        _control_shape(lint, c)
    state = lint.device.state(c.bind) if c.bind else None
    if c.bind:
        _binding(lint, c, state)
    if c.shows:
        where = lint.at(c, "shows")
        if lint.device.state(c.shows) is None:
            lint.report("E010", where, f"undefined state variable '{c.shows}'",
                        lint.suggest(c.shows, lint.symbols.names("state")))
    if c.default is not None:
        values = state.values if state is not None and state.type == "enum" else c.positions
        if c.default not in values:
            lint.report("E016", lint.at(c, "default"),
                        f"the default '{c.default}' is not a position of {c.name}",
                        lint.suggest(c.default, values) or (f"the positions are {_list(values)}"
                                                            if values else None))
    types.condition(c.lit)
    _geometry(lint, c)
    if c.angles is not None:
        _angles(lint, c, c.angles)


def _angles(lint: Lint, c: M.Control, a: M.PositionAngles) -> None:
    """`positions P at ANGLE, ...`: every named position once, in an angle unit, detents that
    do not overlap, inside the rotation range; a numeric rotate resolves through them."""
    where = lint.at(c, "kw.positions")
    if not c.positions:
        lint.report("E019", where, f"{c.name} has no named positions to give angles to",
                    f"declare them: control {c.name}: {c.kind} {{A, B}}")
        return
    names = a.positions
    _duplicates(lint, a, names, "positions", f"the angles of {c.name}")
    for i, n in enumerate(names):
        if n not in c.positions:
            lint.report("E012", lint.at(a, f"positions.{i}"), f"'{n}' is not a position of "
                        f"{c.name}", lint.suggest(n, c.positions)
                        or f"the positions are {_list(c.positions)}")
    missing = [p for p in c.positions if p not in names]
    if missing:
        lint.report("E019", where, f"the angles of {c.name} leave out {_list(missing)}",
                    "give every position its pointer angle")
    unit_ok = _unit_decl(lint, a, a.unit, "unit", "deg", f"the angles of {c.name}")
    if a.tolerance < 0:
        lint.report("E015", where, f"the detent tolerance of {c.name} is negative")
    at = sorted(a.pairs, key=lambda e: e[1])
    for (n1, v1), (n2, v2) in zip(at, at[1:], strict=False):
        if v2 - v1 <= 2 * a.tolerance:
            lint.report("E019", where, f"the detents of {n1} and {n2} on {c.name} overlap "
                        f"({X.fmt_number(v1)} and {X.fmt_number(v2)}, tolerance "
                        f"{X.fmt_number(a.tolerance)})", "an angle must point at one position")
    g = c.geometry
    if g.rotation is None or not unit_ok or not at:
        return
    try:
        lo, hi = (U.convert(b, g.rotation_unit, a.unit) if g.rotation_unit and a.unit else b
                  for b in g.rotation)
    except U.UnitError:
        return  # the rotation's unit is reported by _geometry
    for n, v in at:
        if not lo - 1e-9 <= v <= hi + 1e-9:
            lint.report("E019", where, f"{n} at {X.fmt_number(v)} lies outside the rotation "
                        f"range of {c.name} ({X.fmt_number(lo)} .. {X.fmt_number(hi)})")


def _control_shape(lint: Lint, c: M.Control) -> None:
    """What a control of each kind must and must not declare (E019)."""
    where = lint.item_name(c)
    k = K.KINDS[c.kind]
    positional = k.setting == "positions"
    if positional and not c.positions and not c.bind:
        lint.report("E019", where, f"{c.name} is {_a(c.kind)} but declares no positions",
                    f"write `control {c.name}: {c.kind} {{A, B}}` or bind it to an enum "
                    "variable")
    if c.positions and not positional:
        lint.report("E019", where, f"{c.name} is {_a(c.kind)}; only "
                    f"{K.plurals(lambda o: o.setting == 'positions')} have positions")
    if k.setting == "number" and c.range is None and not c.bind:
        lint.report("E019", where, f"the {k.noun} {c.name} declares no range",
                    f"write `control {c.name}: {c.kind} [0, 60] Hz` or bind it to a number "
                    "variable")
    if c.range is not None and not k.ranged:
        lint.report("E019", where, f"{c.name} is {_a(c.kind)}; only "
                    f"{K.plurals(lambda o: o.ranged)} have a numeric range")
    if k.lamp and c.lit is None:
        lint.report("E019", where, f"the {k.noun} {c.name} does not say when it is lit",
                    "add `lit when CONDITION` to its body")
    if c.lit is not None and not k.lamp:
        lint.report("E019", c.lit.span or where, f"{c.name} is {_a(c.kind)}; only "
                    f"{K.plurals(lambda o: o.lamp)} have `lit when`")
    if k.shows == "required" and c.shows is None:
        lint.report("E019", where, f"the {k.noun} {c.name} does not say what it shows",
                    "add `shows VARIABLE` to its body")
    if c.shows is not None and k.shows is None:
        lint.report("E019", lint.at(c, "kw.shows"), f"{c.name} is {_a(c.kind)}; only "
                    f"{K.plurals(lambda o: o.shows is not None)} have `shows`")
    size = c.geometry.size
    if size is not None and (size[0] <= 0 or size[1] <= 0):
        lint.report("E019", lint.at(c, "kw.size"), f"the size of {c.name} must be "
                    "positive")


def _binding(lint: Lint, c: M.Control, state: M.StateVar | None) -> None:
    """`bind VAR`: the control's setting is VAR, so their domains must agree (E018)."""
    assert c.bind is not None
    where = lint.at(c, "bind")
    if state is None:
        s = lint.symbols.get(c.bind)
        lint.report("E010", where, f"undefined state variable '{c.bind}'",
                    lint.suggest(c.bind, lint.symbols.names("state"))
                    or (f"'{c.bind}' is a {s.kind}; bind names a state variable" if s else None))
        return
    k = K.KINDS.get(c.kind)  # an unknown kind (E010) is checked by its declaration alone
    if k is not None and k.setting is None:
        lint.report("E018", where, f"{c.name} is {_a(c.kind)} and has no setting to bind",
                    f"{K.plurals(lambda o: o.shows is not None)} use `shows VAR`; "
                    f"{K.plurals(lambda o: o.lamp)} use `lit when C`" if k.passive else
                    "a button's effect is written as an action rule: action press(...) { set ... }")
        return
    if (k is not None and k.setting == "positions") or c.positions:
        if state.type != "enum":
            lint.report("E018", where, f"{c.name} has positions but {c.bind} is "
                        f"{_a(state.type)} variable", "bind a positional control to an enum "
                        "variable")
        elif c.positions and set(c.positions) != set(state.values):
            missing = [v for v in state.values if v not in c.positions]
            extra = [p for p in c.positions if p not in state.values]
            parts = []
            if extra:
                parts.append(f"positions not in {c.bind}: {_list(extra)}")
            if missing:
                parts.append(f"values of {c.bind} with no position: {_list(missing)}")
            lint.report("E018", where, f"the positions of {c.name} differ from the values of "
                        f"{c.bind}", "; ".join(parts))
        return
    if k is not None and k.setting == "number":
        if state.type != "number":
            lint.report("E018", where, f"the {k.noun} {c.name} is bound to {c.bind}, "
                        f"{_a(state.type)} variable", f"bind {_a(k.noun)} to a number variable")
        elif c.unit is not None and U.is_unit(c.unit) and U.is_unit(state.unit) and \
                not U.same_dimension(c.unit, state.unit):
            lint.report("E014", where, f"{c.name} is in {c.unit} but {c.bind} is in "
                        f"{state.unit or 'no unit'}",
                        f"the dimensions differ: {U.dimension(c.unit)} vs "
                        f"{U.dimension(state.unit)}")


def _geometry(lint: Lint, c: M.Control) -> None:
    g = c.geometry
    _unit_decl(lint, c, g.at_unit, "at_unit", "mm", f"the position of {c.name}")
    _unit_decl(lint, c, g.size_unit, "size_unit", "mm", f"the size of {c.name}")
    _unit_decl(lint, c, g.rotation_unit, "rotation_unit", "deg", f"the rotation of {c.name}")
    if g.rotation is not None and g.rotation[0] > g.rotation[1]:
        lint.report("E015", lint.at(c, "kw.rotation"), f"the rotation range of {c.name} "
                    "is inverted", "write the lower bound first")
    for attr, ref in _GEOMETRY_UNITS:
        q: X.Quantity | None = getattr(g, attr)
        if q is None:
            continue
        if q.unit is None:
            continue
        if not U.is_unit(q.unit):
            lint.report("E014", q.span, f"unknown unit '{q.unit}'")
        elif not U.same_dimension(q.unit, ref):
            lint.report("E014", q.span, f"the {attr} of {c.name} is in {q.unit} "
                        f"({U.dimension(q.unit)}), expected a unit like {ref} "
                        f"({U.dimension(ref)})")


# ------------------------------------------------------------------ parameters


def _parameter(lint: Lint, types: Types, p: M.Parameter) -> None:
    unit_ok = _unit_decl(lint, p, p.unit, "unit")
    range_ok = _interval(lint, p, p.interval, p.name)
    t = VType("number", unit=p.unit if unit_ok else None, range=p.interval, what=p.name)
    if p.nominal is not None and unit_ok and types.fits(t, p.nominal) and range_ok:
        types.in_range(t, p.nominal, "E015")
    tol = p.tolerance
    tol_type = VType("number", unit=t.unit, what=f"the tolerance of {p.name}")
    if tol is not None and unit_ok and types.fits(tol_type, tol) and tol.value < 0:
        lint.report("E015", tol.span, f"the tolerance of {p.name} is negative",
                    "a tolerance widens the range on both sides: write it positive")
    if p.applies_to is None:
        return
    where = lint.at(p, "applies_to")
    sym = lint.symbols.get(p.applies_to)
    if sym is None or sym.kind not in ("state", "control"):
        pool = lint.symbols.names("state", "control")
        lint.report("E010", where, f"undefined control or state variable '{p.applies_to}'",
                    lint.suggest(p.applies_to, pool))
        return
    d = sym.domain
    if d is None or d.type != "number":
        lint.report("E013", where, f"{p.name} is a number range but {p.applies_to} is "
                    f"{'not a number' if d is None else _a(d.type)}",
                    "a parameter constrains a knob or a number variable")
    elif unit_ok and U.is_unit(d.unit) and not U.same_dimension(p.unit, d.unit):
        lint.report("E014", where, f"{p.name} is in {p.unit or 'no unit'} but "
                    f"{p.applies_to} is in {d.unit or 'no unit'}",
                    f"the dimensions differ: {U.dimension(p.unit)} vs {U.dimension(d.unit)}")
