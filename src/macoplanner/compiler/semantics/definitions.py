"""Definitions the compiled model resolves by name: modes, LED logic, one-atom conditions.

Modes and LED `lit` conditions may use each other in any order, so they are lowered on demand
(`Definitions`); `verify_table` lowers every one-atom condition over the device's names once,
so that a plan's `verify` step is looked up instead of parsed at check time.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any, Protocol

from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.patterns import PatternTable
from macoplanner.compiler.semantics.symtab import Symbols
from macoplanner.compiler.semantics.unitconv import UnitTable
from macoplanner.ir_schema import kinds as K

if TYPE_CHECKING:  # the warm check path unpickles the model without the IR
    from macoplanner.ir_schema import model as M


class Compiler(Protocol):
    """What lowering a definition needs of the device compiler."""

    device: M.Device
    units: UnitTable
    patterns: PatternTable

    def error(self, code: str, message: str, span: Any, help: str | None = None) -> None: ...

    def lower_error(self, e: C.LowerError, fallback: Any) -> None: ...


def verify_table(sym: Symbols, units: UnitTable) -> dict[str, C.LCond]:
    """Every one-atom condition over the device's names, lowered, by canonical text: a
    variable or control against each of its values (== and !=), an LED against ON/OFF, a
    boolean or a mode on its own or negated."""
    from macoplanner.ir_schema import expr as X

    low = C.Lowerer(sym, units)
    exprs: list[Any] = []
    names = [*(s.name for s in sym.slots), *(c for c in sym.controls
                                               if c not in sym.slot_index)]
    for name in names:
        c = sym.controls.get(name)
        if c is not None and K.of(c.kind).lamp:
            values: tuple[str, ...] = ("ON", "OFF")
        else:
            slot = sym.slot_of(name)
            if slot is None:
                continue
            info = sym.slots[slot]
            if info.type == "bool":
                exprs += [X.Ref(name=name), X.Not(arg=X.Ref(name=name))]
                exprs += [X.Cmp(left=X.Ref(name=name), op=op, right=X.BoolLit(value=v))
                          for op in ("==", "!=") for v in (True, False)]
                continue
            values = info.values
        exprs += [X.Cmp(left=X.Ref(name=name), op=op, right=X.Ref(name=v))
                  for op in ("==", "!=") for v in values]
    for m in sym.modes:
        exprs += [X.Ref(name=m), X.Not(arg=X.Ref(name=m))]
    out: dict[str, C.LCond] = {}
    for e in exprs:
        try:
            out[X.to_text(e)] = low.lower(e)
        except C.LowerError:
            continue
    return out


class Definitions:
    """Lowers modes and LED `lit` conditions on demand, so that they may use each other in
    any order; a definition that uses itself is an error."""

    def __init__(self, compiler: Compiler, sym: Symbols) -> None:
        d = compiler.device
        self.compiler = compiler
        self.sym = sym
        self.modes = {m.name: m for m in d.modes}
        self.leds = {c.name: c for c in d.controls if K.of(c.kind).lamp and c.lit is not None}
        self.names = set(self.modes)
        self.visiting: set[str] = set()

    def lower(self, name: str, span: Any) -> C.LCond:
        from macoplanner.ir_schema import expr as X

        sym = self.sym
        if name in sym.modes:
            return sym.modes[name]
        if name in self.leds and sym.controls[name].lit is not None:
            return sym.controls[name].lit
        if name not in self.modes and name not in self.leds:  # an LED without `lit`
            return C.FALSE
        item = self.modes.get(name) or self.leds[name]
        expr = item.predicate if name in self.modes else item.lit
        if name in self.visiting:
            self.compiler.error("E013", f"'{name}' is defined in terms of itself", item.span)
            return C.FALSE
        self.visiting.add(name)
        try:
            lowered = C.Lowerer(sym, self.compiler.units, self.compiler.patterns,
                                modes=self).lower(expr)
        except C.LowerError as e:
            self.compiler.lower_error(e, item.span)
            lowered = C.FALSE
        finally:
            self.visiting.discard(name)
        if name in self.modes:
            sym.modes[name] = lowered
            sym.mode_texts[name] = X.to_text(expr)
        else:
            sym.controls[name] = replace(sym.controls[name], lit=lowered,
                                         lit_text=X.to_text(expr))
        return lowered
