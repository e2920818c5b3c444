"""The action model (action rules, autos) and safety clauses.

An action rule's pattern must name a control its primitive applies to (E017); its `requires`
are state conditions and its effects set state variables with values of their type. `$value`
and `$seconds` exist only where the rule's primitive gives them (toggle/rotate, wait).
"""

from __future__ import annotations

from macoplanner.compiler.lint.context import Lint
from macoplanner.compiler.lint.types import Types


def check_actions(lint: Lint, types: Types) -> None:
    for a in lint.device.actions:
        types.pattern(a.pattern)
        params = types.action_params(a.pattern)
        for r in a.requires:
            types.condition(r.condition, params=params)
        for e in a.effects:
            types.effect(e, params)
    for auto in lint.device.autos:
        types.condition(auto.when)
        for e in auto.effects:
            types.effect(e, None)
    for k in lint.device.safety:
        types.condition(k.trigger)
        for p in k.forbid:
            types.pattern(p)
