"""The project's LTLf engine: evaluate, translate to minimal DFAs, query, export.

Finite-trace semantics (De Giacomo & Vardi 2013) on non-empty traces; a trace is a sequence of
sets of the atom texts true at each position. Operators and how they behave at the ends of a
trace (each row is checked by `tests/test_ltlf_semantics_table.py` against the reference
evaluator and the DFA; "—" means "no simpler than the formula itself"):

| formula | meaning                                              | at the last position | at the first position | on a one-position trace |
|---------|------------------------------------------------------|----------------------|-----------------------|-------------------------|
| `!a`    | a does not hold now                                  | —                    | —                     | `!a`                    |
| `X a`   | a next position exists and a holds there (strong)    | `false`              | —                     | `false`                 |
| `WX a`  | this is the last position, or a holds at the next    | `true`               | —                     | `true`                  |
| `F a`   | a holds now or at a later position                   | `a`                  | —                     | `a`                     |
| `G a`   | a holds now and at every later position              | `a`                  | —                     | `a`                     |
| `a U b` | b holds now or later, a at every position before     | `b`                  | —                     | `b`                     |
| `a R b` | b holds up to and including the first a, or always   | `b`                  | —                     | `b`                     |
| `a W b` | a U b, or a at every position from now on            | `a \\| b`            | —                     | `a \\| b`               |
| `Y a`   | a previous position exists and a held there          | —                    | `false`               | `false`                 |
| `O a`   | a holds now or held at an earlier position           | —                    | `a`                   | `a`                     |
| `H a`   | a holds now and held at every earlier position       | —                    | `a`                   | `a`                     |
| `a S b` | b held at some point, a at every position after it   | —                    | `b`                   | `b`                     |

`X` and `WX` are duals (`!X a` is `WX !a`); `WX false` holds exactly at the last position.
A DFA reads a trace from position 0; `earliest_violation` is the first index after which no
continuation is accepted (or the last index for an eventuality still unmet at the end).
"""

from macoplanner.compiler.ltlf.dfa import (
    DFA,
    compile_dfa,
    distinguishing_trace,
    equivalent,
    includes,
    inclusion_counterexample,
)
from macoplanner.compiler.ltlf.export import to_dict, to_dot, to_hoa, to_json
from macoplanner.compiler.ltlf.product import LazyProduct, ProductRunner, product
from macoplanner.compiler.ltlf.reference import holds

__all__ = [
    "DFA", "LazyProduct", "ProductRunner", "compile_dfa", "distinguishing_trace", "equivalent",
    "holds", "includes", "inclusion_counterexample", "product", "to_dict", "to_dot", "to_hoa",
    "to_json",
]
