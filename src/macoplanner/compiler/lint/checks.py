"""The static checks of a loaded spec, device by device, in one pass each.

Static checks need only the IR, the spec texts (for exact positions) and the manuals; the
semantic checks (automata, z3 over rules, procedure replay) are a separate layer that
`command.py` runs afterwards through `lint.semantic.semantic_checks`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from macoplanner.compiler.lint.actions import check_actions
from macoplanner.compiler.lint.audit import AuditRow, check_audit
from macoplanner.compiler.lint.context import Lint
from macoplanner.compiler.lint.domains import check_declarations
from macoplanner.compiler.lint.facts import check_permissive_defaults
from macoplanner.compiler.lint.fsm_static import check_fsms
from macoplanner.compiler.lint.layout import check_layout
from macoplanner.compiler.lint.names import check_names
from macoplanner.compiler.lint.provenance import Coverage, Manuals, check_provenance
from macoplanner.compiler.lint.rules import check_rules
from macoplanner.compiler.lint.source import SourceText
from macoplanner.compiler.lint.steps import check_procedures, check_tests
from macoplanner.compiler.lint.types import Types
from macoplanner.grammar.diagnostics import Diagnostic, sort_key
from macoplanner.grammar.loader import LoadResult


@dataclass
class StaticReport:
    diagnostics: list[Diagnostic]
    coverage: dict[str, Coverage] = field(default_factory=dict)
    audit: list[AuditRow] = field(default_factory=list)


def static_checks(result: LoadResult, audit: bool = True) -> StaticReport:
    """Every static check on every device of a spec that loaded without errors, with the
    manual audit (W070: a manual statement the spec neither cites nor waives) unless `audit`
    is False."""
    sources = {f: SourceText(f, pf.text) for f, pf in result.files.items()}
    manuals = Manuals()
    diags: list[Diagnostic] = []
    coverage: dict[str, Coverage] = {}
    rows: list[AuditRow] = []
    for device in result.spec.devices:
        lint = Lint(device, sources)
        types = Types(lint)
        check_names(lint)
        check_declarations(lint, types)
        check_permissive_defaults(lint)
        check_actions(lint, types)
        check_fsms(lint, types)
        check_procedures(lint, types)
        check_tests(lint, types)
        check_rules(lint, types)
        coverage[device.name] = check_provenance(lint, manuals)
        rows += check_audit(lint, manuals, audit)
        check_layout(lint)
        diags.extend(lint.diagnostics)
    return StaticReport(sorted(set(diags), key=sort_key), coverage, rows)
