"""The parser driver: spec files, lone conditions and lone LTLf formulas, one grammar.

The grammar is `maco.lark` (LALR(1), contextual lexer); rule formulas are part of it, so they
are parsed structurally with the rest of a spec. Syntax errors are reported in one vocabulary
(E001; E004 inside a rule's formula) with the expected tokens and a did-you-mean for misspelled
keywords, and parsing resumes after an error so one run reports several. `build.py` turns the
tree into IR; names are not resolved here (that is lint's job).
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from lark import Lark, Tree
from lark.exceptions import (
    LarkError,
    UnexpectedCharacters,
    UnexpectedEOF,
    UnexpectedInput,
    UnexpectedToken,
)

from macoplanner.grammar.build_expr import ExprBuild
from macoplanner.grammar.diagnostics import Diagnostic, SpecError, did_you_mean
from macoplanner.ir_schema import expr as X

if TYPE_CHECKING:
    from macoplanner.grammar.build import DeviceBlock

GRAMMAR = Path(__file__).with_name("maco.lark")
MAX_SYNTAX_ERRORS = 20


@functools.cache
def _lark() -> Lark:
    return Lark.open(
        str(GRAMMAR), parser="lalr", lexer="contextual", propagate_positions=True,
        maybe_placeholders=False, start=["start", "condition", "formula"], cache=True,
    )


@dataclass
class Comment:
    line: int
    column: int
    text: str
    own_line: bool  # nothing but whitespace before it on its line


@dataclass
class ParsedFile:
    file: str
    text: str
    blocks: list[DeviceBlock]
    diagnostics: list[Diagnostic]
    comments: list[Comment]
    # Where the devices' items and clauses were (empty after a syntax error): `fmt` reads the
    # positions of clauses the IR keeps no span for (control attributes, test clauses).
    outline: tuple[Outline, ...] = field(default=(), repr=False, compare=False)


@dataclass(frozen=True)
class Outline:
    """One node of the parse tree without its tokens: the clause's rule name and position."""

    rule: str
    span: tuple[int, int, int, int] | None
    children: tuple[Outline, ...] = ()


#: Devices, items, clauses, attributes: as deep as `fmt` looks.
_OUTLINE_DEPTH = 4


def _outline(tree: Tree, depth: int = _OUTLINE_DEPTH) -> Outline:
    m = tree.meta
    span = None if getattr(m, "empty", True) else (m.line, m.column, m.end_line, m.end_column)
    kids = tuple(_outline(c, depth - 1) for c in tree.children
                 if isinstance(c, Tree)) if depth > 1 else ()
    return Outline(str(tree.data), span, kids)


# ------------------------------------------------------------------ syntax errors

_TOKEN_NAMES = {
    "NAME": "a name", "STRING": "a string", "INT": "an integer", "SIGNED_NUMBER": "a number",
    "PARAM_REF": "$value or $seconds", "CMP": "a comparison operator", "PERCENT": "'%'",
}
_BINARY = frozenset({"&", "|", "->", "<->", "U", "R", "W", "S"})
_UNARY = frozenset({"!", "X", "WX", "F", "G", "Y", "O", "H"})
_PRIMITIVES = frozenset({"move_to", "press", "toggle", "rotate", "wait"})
#: What the end of the input is called, by start symbol.
_END = {"start": "end of file", "condition": "end of condition", "formula": "end of formula"}


@dataclass(frozen=True)
class Problem:
    """One syntax error in words: where (1-based, end exclusive), what, what was expected."""

    line: int
    column: int
    end_line: int
    end_column: int
    message: str
    expected: list[str]
    guess: str | None = None  # a keyword the found name is probably a misspelling of

    @property
    def help(self) -> str | None:
        words = self.expected
        said = ("expected " + (words[0] if len(words) == 1 else
                               f"{', '.join(words[:-1])} or {words[-1]}")) if words else None
        if self.guess is None:
            return said
        return f"did you mean '{self.guess}'?" + (f" ({said})" if said else "")

    def diagnostic(self, file: str, code: str = "E001") -> Diagnostic:
        return Diagnostic(file, self.line, self.column, self.end_line, self.end_column,
                          "error", code, self.message, self.help)


def _describe(term: str, lark: Lark, end: str) -> str:
    if term == "$END":
        return end
    if term in _TOKEN_NAMES:
        return _TOKEN_NAMES[term]
    try:
        pattern = lark.get_terminal(term).pattern
    except KeyError:
        return term
    if pattern.type != "str":
        return term.lower()
    if pattern.value in _BINARY:
        return "an operator"
    if pattern.value in _UNARY:
        return "a unary operator"
    if pattern.value in _PRIMITIVES:
        return "an action pattern"
    return f"'{pattern.value}'"


def _words(terms: set[str], lark: Lark, end: str) -> list[str]:
    """Words first, then quoted tokens, then the end; at most nine."""
    words = sorted({_describe(t, lark, end) for t in terms},
                   key=lambda w: (w == end, w.startswith("'"), w))
    return words[:8] + ["…"] if len(words) > 9 else words


def _keyword_values(terms: set[str], lark: Lark) -> list[str]:
    out = []
    for t in terms:
        try:
            p = lark.get_terminal(t).pattern
        except KeyError:
            continue
        if p.type == "str" and re.fullmatch(r"[a-z_]+", p.value):
            out.append(p.value)
    return out


def _expected(e: UnexpectedToken) -> set[str]:
    """Exact continuations at the error (LALR's `expected` is blurred by default reductions)."""
    try:
        ip = e.interactive_parser
        return set(ip.accepts()) if ip is not None else set(e.expected or ())
    except LarkError:
        return set(e.expected or ())


def _problem(e: UnexpectedInput, text: str, lark: Lark, start: str) -> Problem:
    end = _END[start]
    line, col = max(e.line, 1), max(e.column, 1)
    if isinstance(e, UnexpectedCharacters):
        ch = text[e.pos_in_stream] if e.pos_in_stream < len(text) else ""
        return Problem(line, col, line, col + 1, f"unexpected character {ch!r}",
                       _words(set(e.allowed or ()), lark, end))
    assert isinstance(e, UnexpectedToken | UnexpectedEOF)
    token = getattr(e, "token", None)
    terms = _expected(e) if isinstance(e, UnexpectedToken) else set(e.expected or ())
    expected = _words(terms, lark, end)
    if token is None or token.type == "$END":
        lines = text.split("\n")
        line, col = len(lines), len(lines[-1]) + 1
        return Problem(line, col, line, col + 1, f"unexpected {end}", expected)
    found = str(token)
    width = max(1, len(found.splitlines()[0]) if found else 1)
    guess = None
    if token.type == "NAME" or re.fullmatch(r"[A-Za-z_]\w*", found):
        guess = did_you_mean(found, _keyword_values(terms, lark))
    return Problem(token.line or line, token.column or col, token.end_line or line,
                   token.end_column or col + width, f"unexpected {_show(found)}", expected,
                   guess if guess != found else None)


def _in_formula(e: UnexpectedInput) -> bool:
    """Whether the error lies inside a rule's LTLf formula (`rule NAME = ...` on the stack)."""
    ip = getattr(e, "interactive_parser", None)
    if ip is None:
        return False
    stack = [str(v) if not isinstance(v, Tree) else None for v in ip.parser_state.value_stack]
    return any(stack[i:i + 1] == ["rule"] and stack[i + 2:i + 3] == ["="]
               for i in range(len(stack)))


def _show(tok: str) -> str:
    tok = tok.strip()
    return f"'{tok[:40]}'" if tok else "whitespace"


def parse_source(text: str, file: str) -> ParsedFile:
    """Parse one spec file. Syntax errors come back as diagnostics (never as exceptions)."""
    lark = _lark()
    diags: list[Diagnostic] = []
    comments: list[Comment] = []
    tree: Tree | None = None
    work = text
    while len(diags) < MAX_SYNTAX_ERRORS:
        try:
            tree = lark.parse(work, start="start")
            break
        except UnexpectedInput as e:
            d = _problem(e, text, lark, "start").diagnostic(
                file, "E004" if _in_formula(e) else "E001")
            if diags and (d.line, d.column) <= (diags[-1].line, diags[-1].column):
                break
            diags.append(d)
            if isinstance(e, UnexpectedEOF) or getattr(getattr(e, "token", None), "type",
                                                       None) == "$END":
                break
            work = _blank_statement(work, d.line)
        except Exception as e:  # defensive: lark itself failed
            diags.append(Diagnostic(file, 1, 1, 1, 2, "error", "E001", f"cannot parse: {e}"))
            break
    # Strings are matched (and skipped) too, so a `#` inside one neither starts a comment
    # nor hides a real comment later on the same line.
    for m in re.finditer(r'"(?:[^"\\\n]|\\.)*"|#[^\n]*', text):
        if not m.group(0).startswith("#"):
            continue
        line = text.count("\n", 0, m.start()) + 1
        line_start = text.rfind("\n", 0, m.start()) + 1
        col = m.start() - line_start + 1
        own = text[line_start:m.start()].strip() == ""
        comments.append(Comment(line, col, m.group(0).rstrip(), own))
    if diags or tree is None:
        return ParsedFile(file, text, [], diags, comments)
    try:
        from macoplanner.grammar.build import Build  # the device model: whole files only

        blocks = Build(file).transform(tree)
    except Exception as e:  # tree shape broken by error recovery or an IR validation error
        cause = getattr(e, "orig_exc", e)
        diags.append(Diagnostic(file, 1, 1, 1, 2, "error", "E001", f"cannot build IR: {cause}"))
        return ParsedFile(file, text, [], diags, comments)
    devices = tuple(_outline(c) for c in tree.children if isinstance(c, Tree))
    return ParsedFile(file, text, blocks, diags, comments, devices)


def _blank_statement(text: str, line: int) -> str:
    """Resynchronize after a syntax error: blank the offending line (and, if it opens a
    block, the whole block) so the next parse reports the next independent error.
    Line numbers are kept, so later diagnostics stay exact."""
    lines = text.split("\n")
    i = line - 1
    depth = 0
    j = i
    while j < len(lines):
        code = re.sub(r'"([^"\\]|\\.)*"|#.*', "", lines[j])
        depth += code.count("{") - code.count("}")
        if depth <= 0:
            break
        j += 1
    for k in range(i, min(j, len(lines) - 1) + 1):
        lines[k] = " " * len(lines[k])
    return "\n".join(lines)


class FragmentError(Exception):
    """A lone condition or formula that does not parse."""

    def __init__(self, problem: Problem) -> None:
        super().__init__(f"{problem.line}:{problem.column}: {problem.message}")
        self.problem = problem


def parse_fragment(text: str, start: str, file: str) -> object:
    """Parse `text` from the `condition` or the `formula` start symbol into IR.

    Raises FragmentError; the builder is not recursive, so depth is the caller's limit."""
    lark = _lark()
    try:
        tree = lark.parse(text, start=start)
    except UnexpectedInput as e:
        raise FragmentError(_problem(e, text, lark, start)) from None
    return ExprBuild(file).transform(tree.children[0])


def parse_condition(text: str, file: str = "<condition>") -> X.Expr:
    """Parse a condition in the spec's expression syntax (plan `verify` steps, task goals).

    Raises SpecError with E001 diagnostics whose columns point into `text`; a condition
    nested deeper than `MAX_CONDITION_DEPTH` (500 `!` in a row, say) is one too, since what
    reads it later recurses.
    """
    too_deep = SpecError([Diagnostic(file, 1, 1, 1, 2, "error", "E001", "the condition is "
                                     f"nested deeper than {MAX_CONDITION_DEPTH} levels")])
    try:
        e = parse_fragment(text, "condition", file)
    except FragmentError as err:
        raise SpecError([err.problem.diagnostic(file)]) from None
    except RecursionError:
        raise too_deep from None
    assert not isinstance(e, list)
    if _depth(e) > MAX_CONDITION_DEPTH:
        raise too_deep
    return e  # type: ignore[return-value]


MAX_CONDITION_DEPTH = 64


def _depth(e: object) -> int:
    """How deeply an expression's nodes nest, counted without recursion."""
    deepest = 0
    stack = [(e, 1)]
    while stack:
        node, d = stack.pop()
        deepest = max(deepest, d)
        for name in getattr(type(node), "model_fields", ()):
            v = getattr(node, name)
            for child in v if isinstance(v, tuple | list) else (v,):
                if hasattr(type(child), "model_fields"):
                    stack.append((child, d + 1))
    return deepest
