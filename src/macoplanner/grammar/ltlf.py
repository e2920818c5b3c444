"""Parse LTLf formulas (DESIGN.md §5) into the immutable AST.

The grammar lives in `ltlf.lark` beside this module and is compiled once per process. The LALR parser
builds the AST inline (a transformer applied at each reduction), so no parse tree is kept and
nothing recurses on the input's nesting depth. Any input string either parses or raises
`LtlfSyntaxError`: no other exception escapes.
"""

from __future__ import annotations

import dataclasses
import functools
import threading
from importlib import resources

from lark import Lark, Token, Transformer
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from macoplanner.ir_schema import ltlf as ast
from macoplanner.ir_schema.ltlf import Formula, Span

#: Deeper formulas are rejected: evaluators and printers recurse on the nesting depth.
MAX_DEPTH = 400

KEYWORDS = frozenset({"X", "WX", "F", "G", "U", "R", "W", "Y", "O", "H", "S", "true", "false"})

# Terminal names (grammar) -> words for "expected ..." lists, in display order.
_READABLE: dict[str, str] = {
    "NAME": "an atom", "TRUE": "an atom", "FALSE": "an atom",
    "LPAR": "'('",
    "NOT": "a unary operator", "KW_X": "a unary operator", "KW_WX": "a unary operator",
    "KW_F": "a unary operator", "KW_G": "a unary operator", "KW_Y": "a unary operator",
    "KW_O": "a unary operator", "KW_H": "a unary operator",
    "AND": "an operator", "OR": "an operator", "IMPLIES": "an operator", "IFF": "an operator",
    "KW_U": "an operator", "KW_R": "an operator", "KW_W": "an operator", "KW_S": "an operator",
    "CMP": "a comparison operator",
    "NUMBER": "a number",
    "STAR": "'*'",
    "COMMA": "','",
    "RPAR": "')'",
    "$END": "end of formula",
}
_ORDER = list(dict.fromkeys(_READABLE.values()))


class LtlfSyntaxError(Exception):
    """A formula that does not follow the LTLf grammar; positions are 1-based, end exclusive."""

    def __init__(self, message: str, line: int, column: int, end_line: int, end_column: int,
                 expected: list[str] | None = None) -> None:
        super().__init__(f"{line}:{column}: {message}")
        self.message = message
        self.line = line
        self.column = column
        self.end_line = end_line
        self.end_column = end_column
        self.expected = list(expected or [])

    @property
    def help(self) -> str | None:
        """`expected an atom, '(' or a unary operator`, or None when nothing is known."""
        if not self.expected:
            return None
        if len(self.expected) == 1:
            return f"expected {self.expected[0]}"
        return f"expected {', '.join(self.expected[:-1])} or {self.expected[-1]}"


def readable_expected(terminals: set[str] | frozenset[str]) -> list[str]:
    """Map lark terminal names to the words users read; unknown names pass through quoted."""
    words = {_READABLE.get(t, repr(t)) for t in terminals}
    known = [w for w in _ORDER if w in words]
    return known + sorted(words - set(known))


# ------------------------------------------------------------------ grammar and builder


def _sp(first: Token | Formula, last: Token | Formula) -> Span:
    a = first.span if isinstance(first, Formula) else _tok_span(first)
    b = last.span if isinstance(last, Formula) else _tok_span(last)
    assert a is not None and b is not None
    return Span(a.line, a.column, b.end_line, b.end_column)


def _tok_span(t: Token) -> Span:
    return Span(t.line or 1, t.column or 1, t.end_line or t.line or 1,
                t.end_column or (t.column or 1) + len(t))


class _TooDeep(Exception):
    def __init__(self, span: Span) -> None:
        self.span = span


class _BadKind(Exception):
    """Two names in an argument that are not `any KIND`."""

    def __init__(self, token: Token) -> None:
        self.span = _tok_span(token)


class _Builder(Transformer):  # type: ignore[type-arg]
    """Reductions -> AST nodes. Each new node's hash is taken at once, children first, so
    later hashing never recurses deeply; depth is tracked to enforce MAX_DEPTH."""

    def __init__(self) -> None:
        super().__init__()
        self.depth: dict[int, int] = {}

    def _mk(self, node: Formula, *kids: Formula) -> Formula:
        d = 1 + max((self.depth.get(id(k), 0) for k in kids), default=-1)
        if d > MAX_DEPTH:
            assert node.span is not None
            raise _TooDeep(node.span)
        self.depth[id(node)] = d
        hash(node)
        return node

    # leaves
    def top(self, c: list[Token]) -> Formula:
        return self._mk(ast.Top(span=_tok_span(c[0])))

    def bottom(self, c: list[Token]) -> Formula:
        return self._mk(ast.Bottom(span=_tok_span(c[0])))

    def name(self, c: list[Token]) -> Formula:
        return self._mk(ast.Atom(str(c[0]), span=_tok_span(c[0])))

    def call(self, c: list[object]) -> Formula:
        name, _lp, args, rp = c
        assert isinstance(name, Token) and isinstance(rp, Token) and isinstance(args, list)
        text = f"{name}({', '.join(args)})"
        return self._mk(ast.Atom(text, span=_sp(name, rp)))

    def comparison(self, c: list[tuple[str, Token, Token]]) -> Formula:
        (left, first, _), op, (right, _, last) = c
        return self._mk(ast.Atom(f"{left} {op} {right}", span=_sp(first, last)))

    # atom pieces: (text, first token, last token)
    def args(self, c: list[object]) -> list[str]:
        return [a[0] for a in c if isinstance(a, tuple)]

    def arg_name(self, c: list[Token]) -> tuple[str, Token, Token]:
        return (str(c[0]), c[0], c[0])

    def arg_star(self, c: list[Token]) -> tuple[str, Token, Token]:
        return ("*", c[0], c[0])

    def arg_kind(self, c: list[Token]) -> tuple[str, Token, Token]:
        """`any button`: any control of one kind (the spec language's kind wildcard)."""
        if str(c[0]) != "any":
            raise _BadKind(c[0])
        return (f"any {c[1]}", c[0], c[1])

    operand_name = arg_name
    operand_bool = arg_name

    def number(self, c: list[Token]) -> tuple[str, Token, Token]:
        return (str(c[0]), c[0], c[0])

    def quantity(self, c: list[Token]) -> tuple[str, Token, Token]:
        return (f"{c[0]} {c[1]}", c[0], c[1])

    def group(self, c: list[object]) -> Formula:
        """The inner node, its span widened to the parentheses (what a caret should cover)."""
        lp, inner, rp = c
        assert isinstance(inner, Formula) and isinstance(lp, Token) and isinstance(rp, Token)
        return self._mk(dataclasses.replace(inner, span=_sp(lp, rp)),  # type: ignore[type-var]
                        *inner.children)

    # operators
    def _un(self, cls: type, c: list[object]) -> Formula:
        op, a = c
        assert isinstance(op, Token) and isinstance(a, Formula)
        return self._mk(cls(a, span=_sp(op, a)), a)

    def _bin(self, cls: type, c: list[object]) -> Formula:
        a, _op, b = c
        assert isinstance(a, Formula) and isinstance(b, Formula)
        return self._mk(cls(a, b, span=_sp(a, b)), a, b)

    def not_(self, c: list[object]) -> Formula:
        return self._un(ast.Not, c)

    def next(self, c: list[object]) -> Formula:
        return self._un(ast.Next, c)

    def weak_next(self, c: list[object]) -> Formula:
        return self._un(ast.WeakNext, c)

    def eventually(self, c: list[object]) -> Formula:
        return self._un(ast.Eventually, c)

    def always(self, c: list[object]) -> Formula:
        return self._un(ast.Always, c)

    def yesterday(self, c: list[object]) -> Formula:
        return self._un(ast.Yesterday, c)

    def once(self, c: list[object]) -> Formula:
        return self._un(ast.Once, c)

    def historically(self, c: list[object]) -> Formula:
        return self._un(ast.Historically, c)

    def until(self, c: list[object]) -> Formula:
        return self._bin(ast.Until, c)

    def release(self, c: list[object]) -> Formula:
        return self._bin(ast.Release, c)

    def weak_until(self, c: list[object]) -> Formula:
        return self._bin(ast.WeakUntil, c)

    def since(self, c: list[object]) -> Formula:
        return self._bin(ast.Since, c)

    def and_(self, c: list[object]) -> Formula:
        return self._bin(ast.And, c)

    def or_(self, c: list[object]) -> Formula:
        return self._bin(ast.Or, c)

    def implies(self, c: list[object]) -> Formula:
        return self._bin(ast.Implies, c)

    def iff(self, c: list[object]) -> Formula:
        return self._bin(ast.Iff, c)


@functools.cache
def _grammar_text() -> str:
    return resources.files("macoplanner.grammar").joinpath("ltlf.lark").read_text("utf-8")


_BUILDER = _Builder()
_LOCK = threading.Lock()


@functools.cache
def _lark() -> Lark:
    """The LALR tables, built once, with the AST builder applied at each reduction. Terminals
    are lexed globally (basic lexer) so the reserved words are keywords everywhere, including
    where only an atom could follow (`x == X` is an error, not a comparison with `X`)."""
    return Lark(_grammar_text(), parser="lalr", lexer="basic", maybe_placeholders=False,
                transformer=_BUILDER)


# ------------------------------------------------------------------ public entry point


def parse_formula(text: str, *, line: int = 1, column: int = 1) -> Formula:
    """Parse `text`; `line`/`column` place text[0] in an enclosing file for spans and errors."""
    if not isinstance(text, str):
        raise TypeError(f"formula must be str, not {type(text).__name__}")
    try:
        with _LOCK:  # the builder's depth table is per parse
            _BUILDER.depth.clear()
            try:
                tree = _lark().parse(text)
            finally:
                _BUILDER.depth.clear()
    except _TooDeep as e:
        s = _shift_span(e.span, line, column)
        raise LtlfSyntaxError(f"formula nested too deeply (more than {MAX_DEPTH} levels)",
                              *s) from None
    except _BadKind as e:
        s = _shift_span(e.span, line, column)
        raise LtlfSyntaxError("two names in an argument: write `any KIND` for any control "
                              "of a kind", *s, expected=["','", "')'"]) from None
    except UnexpectedInput as e:
        raise _convert(e, text, line, column) from None
    except (LarkError, RecursionError) as e:  # defensive: the contract is one exception type
        raise LtlfSyntaxError(f"cannot parse formula ({type(e).__name__})", line, column, line,
                              column + 1) from None
    assert isinstance(tree, Formula)
    if line == 1 and column == 1:
        return tree
    return _shift(tree, line, column)


def _shift_span(s: Span, line: int, column: int) -> Span:
    def col(ln: int, c: int) -> int:
        return c + column - 1 if ln == 1 else c

    return Span(s.line + line - 1, col(s.line, s.column), s.end_line + line - 1,
                col(s.end_line, s.end_column))


def _shift(f: Formula, line: int, column: int) -> Formula:
    """Rebuild `f` with every span moved by the enclosing file's offset (children first)."""
    memo: dict[int, Formula] = {}
    for g in _postorder_all(f):
        span = _shift_span(g.span, line, column) if g.span is not None else None
        if isinstance(g, ast.Atom):
            new: Formula = ast.Atom(g.text, span=span)
        elif isinstance(g, ast.Unary):
            new = type(g)(memo[id(g.a)], span=span)
        elif isinstance(g, ast.Binary):
            new = type(g)(memo[id(g.a)], memo[id(g.b)], span=span)
        else:
            new = type(g)(span=span)
        hash(new)
        memo[id(g)] = new
    return memo[id(f)]


def _postorder_all(f: Formula) -> list[Formula]:
    """Every node occurrence (by identity), children first; iterative."""
    out: list[Formula] = []
    stack: list[tuple[Formula, bool]] = [(f, False)]
    while stack:
        g, done = stack.pop()
        if done:
            out.append(g)
            continue
        stack.append((g, True))
        stack.extend((c, False) for c in reversed(g.children))
    return out


def _end_position(text: str) -> tuple[int, int]:
    lines = text.split("\n")
    return len(lines), len(lines[-1]) + 1


def _accepted_after(text: str, pos: int) -> list[str]:
    """What the parser would accept after text[:pos] (for errors the lexer raises)."""
    try:
        ip = _lark().parse_interactive(text[:pos])
        for _ in ip.iter_parse():
            pass
        return readable_expected(ip.accepts())
    except (LarkError, _TooDeep, _BadKind, RecursionError):
        return []


def _accepted(e: UnexpectedToken) -> list[str]:
    """Exact continuations at the error (LALR's `expected` is blurred by default reductions)."""
    try:
        ip = e.interactive_parser
        return readable_expected(ip.accepts()) if ip is not None else []
    except (LarkError, _TooDeep, _BadKind, RecursionError):
        return readable_expected(set(e.expected or ()))


def _convert(e: UnexpectedInput, text: str, line: int, column: int) -> LtlfSyntaxError:
    """Lark's exception -> LtlfSyntaxError with readable expectations and file positions."""
    if isinstance(e, UnexpectedCharacters):
        ln, col = e.line, e.column
        ch = text[e.pos_in_stream] if 0 <= e.pos_in_stream < len(text) else ""
        expected = _accepted_after(text, e.pos_in_stream)
        msg = f"unexpected character {ch!r}"
        span = Span(ln, col, ln, col + 1)
    elif isinstance(e, UnexpectedToken):
        tok = e.token
        expected = _accepted(e)
        if tok.type == "$END":
            ln, col = _end_position(text)
            span = Span(ln, col, ln, col + 1)
            msg = "empty formula" if not text.strip() else "unexpected end of formula"
        else:
            span = _tok_span(tok)
            if tok.type.startswith("KW_") or tok.type in ("TRUE", "FALSE"):
                what = f"keyword {str(tok)!r}"
            elif tok.type in ("NAME", "NUMBER"):
                what = f"{'name' if tok.type == 'NAME' else 'number'} {str(tok)!r}"
            else:
                what = repr(str(tok))
            msg = f"unexpected {what}"
    else:  # UnexpectedEOF (not raised by LALR, kept for safety)
        ln, col = _end_position(text)
        span = Span(ln, col, ln, col + 1)
        expected = readable_expected(set(getattr(e, "expected", ()) or ()))
        msg = "unexpected end of formula"
    s = _shift_span(span, line, column)
    return LtlfSyntaxError(msg, s.line, s.column, s.end_line, s.end_column, expected)
