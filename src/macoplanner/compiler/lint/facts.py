"""W034: a fact assumed to hold by default, where a constraint needs it and nobody sees it.

`state area_clear: bool = true` that a safety clause, `requires`, FSM guard or rule reads
permissively (`compiler/semantics/facts.py`) lets every plan from a state document that says
nothing pass as if the check had been made. Unless the robot can observe the fact (a control
is bound to it, a display shows or monitors it, an LED's `lit` reads it), the default should
be `= unknown`: the checker then asks for it (fail closed) instead of assuming it.
"""

from __future__ import annotations

from macoplanner.compiler.lint.context import Lint
from macoplanner.compiler.semantics.facts import readings
from macoplanner.ir_schema import expr as X


def observed(lint: Lint) -> set[str]:
    """State variables the panel shows: bound, displayed, monitored or read by an LED."""
    d = lint.device
    out = {c.bind for c in d.controls if c.bind} | {c.shows for c in d.controls if c.shows}
    out |= {r.target for r in d.relations if r.relation == "monitors"}
    for c in d.controls:
        if c.lit is not None:
            for a in X.atoms_of(c.lit):
                out |= {o.name for o in (a, getattr(a, "left", None), getattr(a, "right", None))
                        if isinstance(o, X.Ref)}
    return out


def check_permissive_defaults(lint: Lint) -> None:
    seen = observed(lint)
    readers: dict[str, list[str]] = {}
    for fact, value, where in readings(lint.device):
        if value:
            readers.setdefault(fact, []).append(where)
    for s in lint.device.states:
        if (s.type != "bool" or s.unknown_default or s.name in seen or s.name not in readers
                or not (isinstance(s.default, X.BoolLit) and s.default.value)):
            continue
        by = list(dict.fromkeys(readers[s.name]))
        lint.report("W034", lint.at(s, "name"),
                    f"{s.name} defaults to true, which {', '.join(by)} "
                    f"read{'s' if len(by) == 1 else ''} as the safe case, and the panel does "
                    "not show it",
                    f"declare it `state {s.name}: bool = unknown` so a plan must confirm it")
