"""Parse a lone LTLf formula (the `ltl` verb, tests, benchmarks) with the spec grammar.

A formula is parsed from the `formula` start symbol of `maco.lark`, the rule formulas' own
syntax, so its atoms are typed conditions and action patterns exactly as in a spec. Any input
string either parses or raises `LtlfSyntaxError`: no other exception escapes.
"""

from __future__ import annotations

from macoplanner.grammar.parser import FragmentError, Problem, parse_fragment
from macoplanner.ir_schema import ltlf as ast
from macoplanner.ir_schema.ltlf import Formula

#: Deeper formulas are rejected: evaluators and printers recurse on the nesting depth.
MAX_DEPTH = 400


class LtlfSyntaxError(Exception):
    """A formula that does not follow the grammar; positions are 1-based, end exclusive."""

    def __init__(self, problem: Problem) -> None:
        super().__init__(f"{problem.line}:{problem.column}: {problem.message}")
        self.problem = problem
        self.message = problem.message
        self.line, self.column = problem.line, problem.column
        self.end_line, self.end_column = problem.end_line, problem.end_column
        self.expected = list(problem.expected)

    @property
    def help(self) -> str | None:
        """`expected a name, '(' or a unary operator`, or None when nothing is known."""
        return self.problem.help


def parse_formula(text: str, *, line: int = 1, column: int = 1,
                  file: str = "<formula>") -> Formula:
    """Parse `text`; `line`/`column` place text[0] in an enclosing file for spans and errors."""
    if not isinstance(text, str):
        raise TypeError(f"formula must be str, not {type(text).__name__}")
    # Padding puts every position, of nodes and of errors, where the enclosing file has it.
    padded = "\n" * (line - 1) + " " * (column - 1) + text
    try:
        f = parse_fragment(padded, "formula", file)
    except FragmentError as e:
        raise LtlfSyntaxError(e.problem) from None
    except (RecursionError, ValueError) as e:  # defensive: the contract is one exception type
        raise LtlfSyntaxError(Problem(line, column, line, column + 1,
                                      f"cannot parse formula ({type(e).__name__})", [])) from None
    assert isinstance(f, Formula)
    if ast.depth(f) > MAX_DEPTH:
        s = f.span or ast.Span(line, column, line, column + 1)  # type: ignore[attr-defined]
        raise LtlfSyntaxError(Problem(*s, f"formula nested too deeply (more than {MAX_DEPTH} "
                                      "levels)", []))
    return f
