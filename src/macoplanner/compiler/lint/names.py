"""The device namespace: duplicate declarations (E011), manual aliases, and relations (G).

States, controls, modes, FSMs, procedures, safety clauses, parameters, rules, tests and autos
share one namespace per device, so a second declaration of a name silently shadows nothing:
it is always an error. Relations must use a known relation name and declared endpoints.
"""

from __future__ import annotations

from macoplanner.compiler.lint.context import Lint, kind_of, location_text
from macoplanner.ir_schema import model as M


def check_names(lint: Lint) -> None:
    for first, second in lint.symbols.duplicates:
        name = getattr(second, "name", "?")
        lint.report("E011", lint.item_name(second), f"'{name}' is declared twice",
                    f"it is already declared as {_article(kind_of(first))} at "
                    f"{location_text(first.span)}",
                    ("states, controls, modes, fsms, procedures, safety clauses, parameters, "
                     "rules, tests and autos share one namespace per device",))
    seen: dict[str, M.Manual] = {}
    for m in lint.device.manuals:
        if m.alias in seen:
            lint.report("E011", lint.at(m, "alias"),
                        f"the manual alias '{m.alias}' is declared twice",
                        f"it is already declared at {location_text(seen[m.alias].span)}")
        else:
            seen[m.alias] = m
    for r in lint.device.relations:
        _relation(lint, r)


def _relation(lint: Lint, r: M.Relation) -> None:
    if r.relation not in M.RELATIONS:
        lint.report("E010", lint.at(r, "relation"),
                    f"unknown relation '{r.relation}'",
                    lint.suggest(r.relation, M.RELATIONS)
                    or "relations: " + ", ".join(M.RELATIONS))
    for end, role in ((r.source, "source"), (r.target, "target")):
        if lint.symbols.get(end) is None:
            lint.report("E010", lint.at(r, role),
                        f"undefined name '{end}' in relation",
                        lint.suggest(end, lint.symbols.names()))


def _article(noun: str) -> str:
    return ("an " if noun[:1] in "aeiou" else "a ") + noun
