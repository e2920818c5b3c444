"""The reference verifier: a direct, deliberately plain reading of docs/spec-language.md.

`macoplanner fuzz` compares it with the optimized verifier (`checker.verify`), which compiles
conditions into generated code, tabulates DFAs, caches per-action plans and shares states
between steps. This one shares nothing with that path but the IR and the parsers that build
it (`parsing`): `model` reads a device (names, values, limits, conditions, patterns, units
over the expression trees), `plan` reads a plan document, `verifier` rolls it out and runs
each check, `ltl` decides the LTLf rules with the textbook evaluator
`compiler.ltlf.reference.holds` and a formula progression. Where docs/spec-language.md leaves
a choice open, docs/checker.md decides (rule ids, step numbers of an empty plan, what an
FSM's modes are, an angle turned on a positional control).
"""

from macoplanner.checker.reference.ltl import LtlRule, Unsupported
from macoplanner.checker.reference.model import RefError
from macoplanner.checker.reference.plan import RefInputError, Unknown
from macoplanner.checker.reference.verifier import ReferenceVerifier, RefResult, RefSpecError

__all__ = ["LtlRule", "RefError", "RefInputError", "RefResult", "RefSpecError", "Unknown",
           "ReferenceVerifier", "Unsupported"]
