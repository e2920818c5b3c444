"""The panel layout: controls must not overlap (E050), or a robot could not tell them apart.

Each control with `at` (centre) and `size` is a rectangle w × h, or a circle of diameter w when
its shape is round (or a mushroom e-stop); lengths are compared in millimetres. Touching is
allowed. A control declared `part_of` another (an LED inside an illuminated button) may lie
inside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from macoplanner.compiler.lint.context import Lint, location_text
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema import units as U

ROUND_SHAPES = frozenset({"round", "mushroom"})
EPS = 1e-9


@dataclass(frozen=True)
class Footprint:
    control: M.Control
    x: float
    y: float
    w: float
    h: float
    round: bool

    @property
    def xmin(self) -> float:
        return self.x - self.w / 2

    @property
    def xmax(self) -> float:
        return self.x + self.w / 2

    def text(self) -> str:
        size = f"⌀{X.fmt_number(self.w)}" if self.round else \
            f"{X.fmt_number(self.w)} x {X.fmt_number(self.h)}"
        return (f"{self.control.name} at ({X.fmt_number(self.x)}, {X.fmt_number(self.y)}) mm, "
                f"{size} mm")


def footprint(c: M.Control) -> Footprint | None:
    g = c.geometry
    if g.at is None or g.size is None:
        return None
    try:
        x, y = (U.to_mm(v, g.at_unit) for v in g.at)
        w, h = (U.to_mm(v, g.size_unit) for v in g.size)
    except U.UnitError:
        return None  # reported by the declaration checks
    if w <= 0 or h <= 0:
        return None
    rnd = g.shape in ROUND_SHAPES
    return Footprint(c, x, y, w, w if rnd else h, rnd)


def overlap(a: Footprint, b: Footprint) -> bool:
    if a.round and b.round:
        return math.hypot(a.x - b.x, a.y - b.y) < (a.w + b.w) / 2 - EPS
    if not a.round and not b.round:
        return (abs(a.x - b.x) < (a.w + b.w) / 2 - EPS
                and abs(a.y - b.y) < (a.h + b.h) / 2 - EPS)
    circle, rect = (a, b) if a.round else (b, a)
    # distance from the circle's centre to the nearest point of the rectangle
    dx = max(abs(circle.x - rect.x) - rect.w / 2, 0.0)
    dy = max(abs(circle.y - rect.y) - rect.h / 2, 0.0)
    return math.hypot(dx, dy) < circle.w / 2 - EPS


def check_layout(lint: Lint) -> None:
    allowed = {frozenset((r.source, r.target)) for r in lint.device.relations
               if r.relation == "part_of"}
    prints = [f for c in lint.device.controls if (f := footprint(c)) is not None]
    order = {id(f.control): i for i, f in enumerate(prints)}
    prints.sort(key=lambda f: f.xmin)
    active: list[Footprint] = []
    for f in prints:
        active = [a for a in active if a.xmax > f.xmin + EPS]
        for a in active:
            if frozenset((a.control.name, f.control.name)) in allowed or not overlap(a, f):
                continue
            first, second = (a, f) if order[id(a.control)] < order[id(f.control)] else (f, a)
            lint.report("E050", lint.item_name(second.control),
                        f"{second.control.name} overlaps {first.control.name} on the panel",
                        f"{second.text()}; {first.text()}",
                        (f"{first.control.name} is declared at "
                         f"{location_text(first.control.span)}",))
        active.append(f)
