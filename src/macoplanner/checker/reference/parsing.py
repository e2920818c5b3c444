"""The only places where the reference verifier reads text: a rule's formula, a rule atom's
condition, and a plan's `verify` condition. Each is the spec's own parser, so the reference
reads the same trees the spec author wrote; nothing of the optimized path is involved.

Kept apart so that the rest of the package imports only the IR: once rules reach the IR as
trees, the first two become field reads.
"""

from __future__ import annotations

from macoplanner.compiler.ltlf import ast
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import model as M


class ConditionSyntaxError(Exception):
    """A condition text that does not parse."""


def rule_formula(rule: M.Rule) -> ast.Formula:
    """The rule's LTLf formula."""
    from macoplanner.compiler.ltlf import parse_formula

    return parse_formula(rule.formula)


def atom_condition(atom: ast.Atom) -> X.Expr:
    """What an atom of a rule's formula says: a condition on the state or an action pattern."""
    from macoplanner.grammar.parser import parse_condition

    return parse_condition(atom.text)


def verify_condition(text: str) -> X.Expr:
    """A plan's `verify` condition, in the spec's condition syntax."""
    from macoplanner.grammar.diagnostics import SpecError
    from macoplanner.grammar.parser import parse_condition

    try:
        return parse_condition(text)
    except SpecError as e:
        raise ConditionSyntaxError(str(e)) from None
