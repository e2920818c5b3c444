"""The semantic layer of `lint`: what the spec means, proved with automata, z3 and replay.

`command.py` calls `semantic_checks` after the static checks found no error, so every name
resolves and every value fits its type. Each device is compiled with the checker's own
compiler (the conditions lint reasons about are exactly the ones the verifier evaluates) and
checked for:

* E060 / W062 / W063 / E061 — rules unsatisfiable, vacuous, redundant, or jointly
  unsatisfiable from the initial state (`semantic_rules`);
* E064 — FSM transitions from one mode on one action whose guards overlap (`semantic_fsm`);
* E065 — manual procedures the verifier rejects when run from their precondition state
  (`semantic_procedures`).

A device the checker cannot compile is skipped: the static checks report its problems.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from macoplanner.grammar.diagnostics import Diagnostic, sort_key
from macoplanner.grammar.loader import LoadResult

if TYPE_CHECKING:
    from macoplanner.compiler.lint.semantic_context import Verifier


def semantic_checks(result: LoadResult, verify: Verifier) -> list[Diagnostic]:
    """Every semantic finding of `result`'s devices; `verify` judges the replayed plans."""
    from macoplanner.compiler.lint.context import Lint
    from macoplanner.compiler.lint.semantic_context import DeviceContext
    from macoplanner.compiler.lint.semantic_fsm import check_fsm_guards
    from macoplanner.compiler.lint.semantic_procedures import check_procedures
    from macoplanner.compiler.lint.semantic_rules import check_rules
    from macoplanner.compiler.lint.source import SourceText
    from macoplanner.compiler.semantics.compiled import CompileError, compile_device

    sources = {f: SourceText(f, pf.text) for f, pf in result.files.items()}
    out: list[Diagnostic] = []
    for device in result.spec.devices:
        try:
            cd = compile_device(device)
        except CompileError:
            continue
        lint = Lint(device, sources)
        ctx = DeviceContext(device, cd, lint, verify)
        check_rules(ctx)
        check_fsm_guards(ctx)
        check_procedures(ctx)
        out.extend(lint.diagnostics)
    return sorted(set(out), key=sort_key)
