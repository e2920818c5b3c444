"""`holds` for gating: App(e, m_t) evaluated by the checker over Abs(m_t).

Gating must judge a predicate exactly as the verifier would, so there is no second evaluator
here: conditions are lowered by the checker's `Lowerer` and evaluated with its three-valued
`eval3` on the abstract state x0 = Abs(m_t). `None` (a value Abs() left unknown, or a
condition the device cannot lower) makes gating omit the check, as the paper prescribes for
checks that cannot be evaluated.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from macoplanner.ir_schema import expr as X

Holds = Callable[[X.Expr], bool | None]


def checker_holds(linked: Any, values: list[Any]) -> Holds:
    """A `holds(expr)` over the abstract state `values` of the checker's `LinkedDevice`."""
    from macoplanner.compiler.semantics import conditions as C

    cd = linked.cd
    lowerer = C.Lowerer(cd.symbols, cd.units)
    memo: dict[str, bool | None] = {}

    def holds(e: X.Expr) -> bool | None:
        key = X.to_text(e)
        if key not in memo:
            try:
                memo[key] = C.eval3(lowerer.lower(e), values)
            except C.LowerError:
                memo[key] = None
        return memo[key]

    return holds
