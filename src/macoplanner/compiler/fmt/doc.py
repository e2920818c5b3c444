"""The layout tree `fmt` prints, and how source comments and blank lines are put back on it.

The printer turns IR into `Node`s: a statement (leaf) or a block `head { ... } tail`. Each node
remembers where its item was in the source (`rng`, from IR spans or, for the few clauses the IR
keeps no span for, the parse tree). Comments carry only a line and whether they were alone on
it, so they are attached by line: an own-line comment to the statement after it, a trailing one
to the statement whose last token it follows. Both rules are stable under re-parsing the
output, which is what makes `fmt` idempotent.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

INDENT = "  "
MAX_COMPACT = 100  # a one-child block is printed on one line only if it fits in this width


class Range(NamedTuple):
    line: int
    column: int
    end_line: int
    end_column: int


class CommentLike(Protocol):
    line: int
    column: int
    text: str
    own_line: bool


@dataclass
class Node:
    head: str
    body: list[Node] | None = None  # None: a one-line statement
    tail: str = ""  # after the closing brace (provenance)
    rng: Range | None = None
    compact: bool = False  # `head { child }` when it has one plain child and it fits
    blank: bool = False  # a blank line before it
    leading: list[tuple[str, bool]] = field(default_factory=list)  # (comment, blank before)
    trailing: str | None = None
    header: str | None = None  # comment at the end of the `{` line
    dangling: list[tuple[str, bool]] = field(default_factory=list)  # before the `}`


# ------------------------------------------------------------------ comments and blank lines


def _blank_before(lines: Sequence[str], line: int) -> bool:
    return line >= 2 and lines[line - 2].strip() == ""


def _holder(nodes: Sequence[Node], c: CommentLike) -> Node | None:
    """The sibling whose source lines hold the comment; for a trailing comment on a line
    shared by several, the last of them (the comment follows its tokens)."""
    inside = [n for n in nodes if n.rng and n.rng.line <= c.line <= n.rng.end_line]
    return max(inside, key=lambda n: (n.rng.line, n.rng.column)) if inside else None


def _distribute(nodes: Sequence[Node], comments: Sequence[CommentLike],
                lines: Sequence[str]) -> list[tuple[str, bool]]:
    """Attach the comments of one sibling list; returns those left after the last sibling."""
    held: dict[int, list[CommentLike]] = {id(n): [] for n in nodes}
    dangling: list[tuple[str, bool]] = []
    ordered = sorted((n for n in nodes if n.rng), key=lambda n: (n.rng.line, n.rng.column))
    for c in comments:
        holder = _holder(nodes, c)
        if holder is not None:
            held[id(holder)].append(c)
            continue
        entry = (c.text, _blank_before(lines, c.line))
        after = next((n for n in ordered if n.rng.line > c.line), None)
        (after.leading if after else dangling).append(entry)
    for n in nodes:
        if n.rng:
            n.blank = _blank_before(lines, n.rng.line)
        _absorb(n, held[id(n)], lines)
    return dangling


def _absorb(n: Node, comments: Sequence[CommentLike], lines: Sequence[str]) -> None:
    """Place the comments that lie within a node's own source lines."""
    if n.body is None:
        for c in comments:
            if not c.own_line and n.rng and c.line == n.rng.end_line:
                n.trailing = c.text
            else:  # inside a statement printed on one line: move it before the statement
                n.leading.append((c.text, False))
        return
    inner = []
    first, last = n.rng.line if n.rng else 0, n.rng.end_line if n.rng else 0
    for c in comments:
        if not c.own_line and c.line == last:
            n.trailing = c.text
        elif not c.own_line and c.line == first and _holder(n.body, c) is None:
            n.header = c.text
        else:
            inner.append(c)
    n.dangling.extend(_distribute(n.body, inner, lines))


def attach(nodes: Sequence[Node], comments: Sequence[CommentLike], text: str
           ) -> list[tuple[str, bool]]:
    """Attach all comments of a file to its top-level nodes; returns the comments after the
    last node."""
    lines = text.split("\n")
    ordered = sorted(comments, key=lambda c: (c.line, c.column))
    return _distribute(nodes, ordered, lines)


# ------------------------------------------------------------------ rendering


def _push(out: list[str], line: str, blank: bool) -> None:
    if blank and out:
        out.append("")
    out.append(line)


def _with_comment(line: str, comment: str | None) -> str:
    return f"{line}  {comment}" if comment else line


def _compact_line(n: Node, ind: str) -> str | None:
    if not (n.compact and n.body and len(n.body) == 1) or n.header or n.dangling:
        return None
    child = n.body[0]
    if child.body is not None or child.leading or child.trailing:
        return None
    line = f"{ind}{n.head} {{ {child.head} }}{n.tail}"
    return line if len(line) <= MAX_COMPACT else None


def _node_lines(n: Node, depth: int) -> list[str]:
    ind = INDENT * depth
    if n.body is None:
        return [_with_comment(ind + n.head, n.trailing)]
    compact = _compact_line(n, ind)
    if compact is not None:
        return [_with_comment(compact, n.trailing)]
    if not n.body and not n.dangling and not n.header:
        return [_with_comment(f"{ind}{n.head} {{}}{n.tail}", n.trailing)]
    out = [_with_comment(f"{ind}{n.head} {{", n.header)]
    out.extend(render(n.body, n.dangling, depth + 1))
    out.append(_with_comment(f"{ind}}}{n.tail}", n.trailing))
    return out


def render(nodes: Sequence[Node], dangling: Sequence[tuple[str, bool]] = (),
           depth: int = 0) -> list[str]:
    """The lines of a sibling list at one indentation; no blank line opens or closes it."""
    ind = INDENT * depth
    out: list[str] = []
    for n in nodes:
        for text, blank in n.leading:
            _push(out, ind + text, blank)
        first, *rest = _node_lines(n, depth)
        _push(out, first, n.blank)
        out.extend(rest)
    for text, blank in dangling:
        _push(out, ind + text, blank)
    return out
