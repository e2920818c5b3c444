"""Parse tree → IR for declarations: state variables, controls and parameters.

Their names, units and intervals are kept with where they are written (`Item.spans`), so
lint points at a unit or a duplicate position without searching the text.
"""

from __future__ import annotations

import re
from typing import Any

from lark import Token, v_args

from macoplanner.grammar.build_expr import At, Spans
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.span import Span

_UNKNOWN_DEFAULT = object()  # `state x: bool = unknown`


def unquote(s: str) -> str:
    body = s[1:-1]
    return re.sub(r"\\(.)", lambda m: {"n": "\n", "t": "\t"}.get(m.group(1), m.group(1)), body)


class Declarations(Spans):
    """States, controls (with their geometry) and parameters."""

    @v_args(meta=True)
    def interval(self, meta, c):
        return At((float(c[0]), float(c[1])), self._span(meta))

    # -- states: the type is (kind, values, unit, range, spans)
    def enum_type(self, c):
        return ("enum", tuple(str(x) for x in c), None, None, self._listed("values", c))

    def bool_type(self, c):
        return ("bool", (), None, None, {})

    def number_type(self, c):
        unit = next((x for x in c if isinstance(x.value, str)), None)
        rng = next((x for x in c if isinstance(x.value, tuple)), None)
        spans = {k: x.span for k, x in (("unit", unit), ("range", rng)) if x and x.span}
        return ("number", (), unit and unit.value, rng and rng.value, spans)

    def unknown_default(self, c):
        return _UNKNOWN_DEFAULT

    @v_args(meta=True)
    def state(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        kind, values, unit, rng, spans = c[1]
        default = c[2] if len(c) > 2 else None
        unknown = default is _UNKNOWN_DEFAULT
        return M.StateVar(name=str(c[0]), type=kind, values=values, unit=unit, range=rng,
                          default=None if unknown else default, unknown_default=unknown,
                          span=self._span(meta), provenance=prov,
                          spans={**self._named(c[0]), **spans})

    # -- controls: every part is (field, value, spans)
    def control_kind(self, c):
        return ("kind", str(c[0]), {"kind": self._tspan(c[0])})

    def positions(self, c):
        return ("positions", tuple(str(x) for x in c), self._listed("positions", c))

    def interval_unit(self, c):
        rng, unit = c[0], (c[1] if len(c) > 1 else None)
        spans = {"range": rng.span} if rng.span else {}
        if unit is not None and unit.span is not None:
            spans["unit"] = unit.span
        return ("range", (rng.value, unit and unit.value), spans)

    def control_body(self, c):
        return ("body", c, {})

    def label(self, c):
        return ("label", unquote(str(c[0])), {})

    def alias(self, c):
        return ("aliases", tuple(unquote(str(x)) for x in c), {})

    @staticmethod
    def _pair_unit(c) -> tuple[list[float], At | None]:
        return [float(x) for x in c if isinstance(x, Token)], next(
            (x for x in c if isinstance(x, At)), None)

    @staticmethod
    def _unit_span(unit: At | None, field: str) -> dict[str, Span]:
        return {field: unit.span} if unit is not None and unit.span is not None else {}

    def at(self, c):
        nums, unit = self._pair_unit(c)
        return ("geom", {"at": (nums[0], nums[1]), "at_unit": unit and unit.value},
                self._unit_span(unit, "at_unit"))

    @v_args(meta=True)
    def size(self, meta, c):
        nums, unit = self._pair_unit(c)
        size = (nums[0], nums[1] if len(nums) > 1 else nums[0])
        geom: dict[str, Any] = {"size": size, "size_unit": unit and unit.value}
        if len(nums) == 1:
            geom["shape"] = "round"
        return ("geom", geom, {**self._unit_span(unit, "size_unit"), **self._kw(meta, "size")})

    @v_args(meta=True)
    def rotation(self, meta, c):
        nums, unit = self._pair_unit(c)
        return ("geom", {"rotation": (nums[0], nums[1]), "rotation_unit": unit and unit.value},
                {**self._unit_span(unit, "rotation_unit"), **self._kw(meta, "rotation")})

    def shape(self, c):
        return ("geom", {"shape": str(c[0])}, {})

    def color(self, c):
        return ("geom", {"color": str(c[0])}, {})

    def stroke(self, c):
        return ("geom", {"stroke": c[0]}, {})

    def travel(self, c):
        return ("geom", {"travel": c[0]}, {})

    def force(self, c):
        return ("geom", {"force": c[0]}, {})

    def bind(self, c):
        return ("bind", str(c[0]), {"bind": self._tspan(c[0])})

    def lit(self, c):
        return ("lit", c[0], {})

    @v_args(meta=True)
    def shows(self, meta, c):
        return ("shows", str(c[0]), {"shows": self._tspan(c[0]), **self._kw(meta, "shows")})

    def readonly(self, c):
        return ("readonly", True, {})

    def default_pos(self, c):
        return ("default", str(c[0]), {"default": self._tspan(c[0])})

    def angle_entry(self, c):
        return (str(c[0]), float(c[1]), self._tspan(c[0]))

    def angle_tolerance(self, c):
        return ("tolerance", float(c[0]))

    @v_args(meta=True)
    def angles(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        entries = [x for x in c if isinstance(x, tuple) and len(x) == 3]
        unit = next((x for x in c if isinstance(x, At)), None)
        tol = next((x[1] for x in c if isinstance(x, tuple) and len(x) == 2), 0.0)
        spans = {f"positions.{i}": e[2] for i, e in enumerate(entries)}
        angles = M.PositionAngles(positions=tuple(e[0] for e in entries),
                                  angles=tuple(e[1] for e in entries),
                                  unit=unit and unit.value, tolerance=tol,
                                  span=self._span(meta), provenance=prov,
                                  spans={**spans, **self._unit_span(unit, "unit")})
        return ("angles", angles, self._kw(meta, "positions"))

    @v_args(meta=True)
    def control(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        kw: dict[str, Any] = {"name": str(c[0])}
        spans = self._named(c[0])
        geom: dict[str, Any] = {}
        explicit_shape = False
        for field, value, at in (a for p in c[1:] for a in (p[1] if p[0] == "body" else (p,))):
            spans.update(at)
            if field == "range":
                kw["range"], kw["unit"] = value
            elif field == "geom":
                g = dict(value)
                if "shape" in g and "size" not in g:
                    explicit_shape = True
                elif explicit_shape:
                    g.pop("shape", None)
                geom.update(g)
            else:
                kw[field] = value
        return M.Control(geometry=M.Geometry(**geom), span=self._span(meta), provenance=prov,
                         spans=spans, **kw)

    # -- parameters
    def param_nominal(self, c):
        return ("nominal", c[0], {})

    def param_tolerance(self, c):
        return ("tolerance", c[0], {})

    def param_for(self, c):
        return ("applies_to", str(c[0]), {"applies_to": self._tspan(c[0])})

    def param_cue(self, c):
        return ("cue", unquote(str(c[0])), {})

    @v_args(meta=True)
    def parameter(self, meta, c):
        c, prov = self._split(list(c), M.Provenance)
        rng = c[1]
        kw: dict[str, Any] = {"name": str(c[0]), "interval": rng.value}
        spans = {**self._named(c[0]), **({"range": rng.span} if rng.span else {})}
        for part in c[2:]:
            if isinstance(part, At):
                kw["unit"] = part.value
                spans.update(self._unit_span(part, "unit"))
            else:
                kw[part[0]] = part[1]
                spans.update(part[2])
        return M.Parameter(span=self._span(meta), provenance=prov, spans=spans, **kw)

    # -- audit justifications
    @v_args(meta=True)
    def waive(self, meta, c):
        """The provenance is the waived statement; lint checks its quote and the reason."""
        prov, reason = c
        return M.Waiver(reason=unquote(str(reason)), span=self._span(meta), provenance=prov,
                        spans={**self._kw(meta, "waive"), "reason": self._tspan(reason)})
