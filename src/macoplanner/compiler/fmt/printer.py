"""IR → canonical spec text.

Everything is printed from the IR (which proves the IR keeps everything a spec says);
expressions and numbers go through `ir_schema.expr` (`to_text`, `fmt_number`), the one
renderer of the expression language, and formulas through `ir_schema.ltlf.to_text`. The
parser's outline is consulted only for *where* the clauses the IR keeps no span for were
(control attributes, test clauses, `initial`, `title`), so their comments and blank lines can
be put back. The author's item order is kept; layout is not.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import Any

from macoplanner.compiler.fmt.doc import Node, Range, attach, render
from macoplanner.grammar.build import DeviceBlock
from macoplanner.grammar.parser import Outline, ParsedFile
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import ltlf
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.span import Span

# ------------------------------------------------------------------ tokens


def quote(s: str) -> str:
    """A string literal that the parser reads back as `s`."""
    body = s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\t", "\\t")
    return f'"{body}"'


def num(v: float) -> str:
    return X.fmt_number(v)


def _unit(u: str | None) -> str:
    return f" {u}" if u else ""


def interval_text(iv: tuple[float, float]) -> str:
    return f"[{num(iv[0])}, {num(iv[1])}]"


def prov_text(p: M.Provenance | None) -> str:
    """` @alias:L` / ` @alias:L-R`, with the quote if any; "" without provenance."""
    if p is None:
        return ""
    lo, hi = p.lines
    lines = str(lo) if lo == hi else f"{lo}-{hi}"
    return f" @{p.manual}:{lines}" + (f" {quote(p.quote)}" if p.quote is not None else "")


def _need(value: Any, what: str) -> Any:
    """IR the grammar cannot express is a caller's bug: say so instead of printing junk."""
    if value is None:
        raise ValueError(f"cannot print {what}")
    return value


def call_text(c: M.ActionCall) -> str:
    """A plan primitive: `press(X)`, `rotate(KNOB, 30 Hz)`, `verify(cond)`, `wait(5 s)`."""
    if c.primitive == "verify":
        return f"verify({X.to_text(_need(c.condition, 'verify without a condition'))})"
    if c.primitive == "wait":
        return f"wait({X.operand_text(_need(c.seconds, 'wait without a duration'))})"
    args = [_need(c.target, f"{c.primitive} without a target")]
    if c.primitive in ("toggle", "rotate"):
        args.append(X.operand_text(_need(c.value, f"{c.primitive} without a value")))
    return f"{c.primitive}({', '.join(args)})"


# ------------------------------------------------------------------ source positions


def _span_rng(span: Span | None) -> Range | None:
    return Range(span.line, span.column, span.end_line, span.end_column) if span else None


def _tree_rng(tree: Outline | None) -> Range | None:
    return Range(*tree.span) if tree is not None and tree.span is not None else None


def _subtrees(tree: Outline | None, *names: str) -> dict[str, Range | None]:
    """Ranges of the named clauses among a tree's children (the first occurrence wins for
    `fsm_initial`, as in the IR; the last for everything else)."""
    found: dict[str, Range | None] = {}
    if tree is None:
        return found
    for ch in tree.children:
        if ch.rule in names:
            if ch.rule == "fsm_initial" and ch.rule in found:
                continue
            found[ch.rule] = _tree_rng(ch)
    return found


def _leaf(text: str, span: Span | None = None, rng: Range | None = None) -> Node:
    return Node(text, rng=rng or _span_rng(span))


def _by_source(nodes: list[Node]) -> list[Node]:
    """Source order when every node has a position (IR order otherwise)."""
    if all(n.rng for n in nodes):
        return sorted(nodes, key=lambda n: (n.rng.line, n.rng.column))  # type: ignore[union-attr]
    return nodes


# ------------------------------------------------------------------ items


def _state(s: M.StateVar) -> str:
    if s.type == "enum":
        ty = "enum {" + ", ".join(s.values) + "}"
    elif s.type == "bool":
        ty = "bool"
    else:
        ty = "number" + _unit(s.unit) + (f" {interval_text(s.range)}" if s.range else "")
    default = (" = unknown" if s.unknown_default else
               f" = {X.operand_text(s.default)}" if s.default is not None else "")
    return f"state {s.name}: {ty}{default}{prov_text(s.provenance)}"


def _size(g: M.Geometry) -> tuple[str | None, bool]:
    """The `size` attribute, and whether it already says `shape round`. A single size means
    a round control, so it is used for equal sides only when a shape is given (an explicit
    shape other than round follows it and wins)."""
    if g.size is None:
        return None, False
    w, h = g.size
    if w == h and g.shape is not None:
        return f"size {num(w)}{_unit(g.size_unit)}", g.shape == "round"
    return f"size {num(w)} x {num(h)}{_unit(g.size_unit)}", False


def _angles(a: M.PositionAngles) -> str:
    entries = ", ".join(f"{name} at {num(v)}" for name, v in a.pairs)
    tol = f" tolerance {num(a.tolerance)}" if a.tolerance else ""
    return f"positions {entries}{_unit(a.unit)}{tol}{prov_text(a.provenance)}"


def _control_attrs(c: M.Control) -> list[tuple[str, str]]:
    """(parse-tree rule name, text) of each attribute, in the canonical order."""
    g = c.geometry
    attrs: list[tuple[str, str]] = []
    if c.label is not None:
        attrs.append(("label", f"label {quote(c.label)}"))
    if c.aliases:
        attrs.append(("alias", "alias " + ", ".join(quote(a) for a in c.aliases)))
    if g.at is not None:
        attrs.append(("at", f"at {num(g.at[0])}, {num(g.at[1])}{_unit(g.at_unit)}"))
    size, round_size = _size(g)
    if size:
        attrs.append(("size", size))
    if g.shape is not None and not round_size:
        attrs.append(("shape", f"shape {g.shape}"))
    if g.color is not None:
        attrs.append(("color", f"color {g.color}"))
    for key in ("stroke", "travel", "force"):
        q = getattr(g, key)
        if q is not None:
            attrs.append((key, f"{key} {X.operand_text(q)}"))
    if g.rotation is not None:
        lo, hi = g.rotation
        attrs.append(("rotation", f"rotation {num(lo)} .. {num(hi)}{_unit(g.rotation_unit)}"))
    if c.angles is not None:
        attrs.append(("angles", _angles(c.angles)))
    if c.bind is not None:
        attrs.append(("bind", f"bind {c.bind}"))
    if c.lit is not None:
        attrs.append(("lit", f"lit when {X.to_text(c.lit)}"))
    if c.shows is not None:
        attrs.append(("shows", f"shows {c.shows}"))
    if c.default is not None:
        attrs.append(("default_pos", f"default {c.default}"))
    if c.readonly:
        attrs.append(("readonly", "readonly"))
    return attrs


def _control(c: M.Control, tree: Outline | None) -> Node:
    head = f"control {c.name}: {c.kind}"
    if c.positions:
        head += " {" + ", ".join(c.positions) + "}"
    elif c.range is not None:
        head += f" {interval_text(c.range)}{_unit(c.unit)}"
    attrs = _control_attrs(c)
    if not attrs:
        return _leaf(head + prov_text(c.provenance), c.span)
    body_tree = next((ch for ch in tree.children if ch.rule == "control_body"),
                     None) if tree else None
    where = _subtrees(body_tree, *(name for name, _ in attrs))
    body = [_leaf(text, rng=where.get(name)) for name, text in attrs]
    return Node(head, body, prov_text(c.provenance), _span_rng(c.span), compact=True)


def _requirement(r: M.Requirement) -> Node:
    text = f"requires {X.to_text(r.condition)}"
    if r.message is not None:
        text += f" else {quote(r.message)}"
    return _leaf(text + prov_text(r.provenance), r.span)


def _only_when(r: M.Requirement) -> Node:
    return _leaf(f"only when {X.to_text(r.condition)}{prov_text(r.provenance)}", r.span)


def _effect(e: M.Effect) -> Node:
    text = f"set {e.var} {e.op} {X.operand_text(e.value)}"
    if e.when is not None:
        text += f" when {X.to_text(e.when)}"
    return _leaf(text + prov_text(e.provenance), e.span)


def _action(a: M.ActionRule) -> Node:
    body = _by_source([_requirement(r) for r in a.requires] + [_only_when(r) for r in a.only_when]
                      + [_effect(e) for e in a.effects])
    return Node(f"action {X.pattern_text(a.pattern)}", body, prov_text(a.provenance),
                _span_rng(a.span), compact=True)


def _auto(a: M.AutoTransition) -> Node:
    return Node(f"auto {a.name} when {X.to_text(a.when)}", [_effect(e) for e in a.effects],
                prov_text(a.provenance), _span_rng(a.span), compact=True)


def _transition(t: M.FsmTransition) -> Node:
    trigger = X.pattern_text(t.trigger) if t.trigger is not None else "auto"
    text = f"transition {', '.join(t.sources)} -> {t.target} on {trigger}"
    if t.guard is not None:
        text += f" when {X.to_text(t.guard)}"
    return _leaf(text + prov_text(t.provenance), t.span)


def _fsm(f: M.Fsm, tree: Outline | None) -> Node:
    body = [_transition(t) for t in f.transitions]
    if f.initial is not None:
        body.insert(0, _leaf(f"initial {f.initial}",
                             rng=_subtrees(tree, "fsm_initial").get("fsm_initial")))
    return Node(f"fsm {f.name}", body, prov_text(f.provenance), _span_rng(f.span))


def _branch(b: M.Branch) -> str:
    if b.kind == "goto":
        return f"goto {b.step}"
    if b.kind == "run":
        return f"run {b.procedure}"
    return "abort"


def _step(s: M.ProcStep) -> Node:
    parts = [f"step {s.index}: {call_text(s.action)}"]
    for key in ("when", "pre", "post"):
        e = getattr(s, key)
        if e is not None:
            parts.append(f"{key} {X.to_text(e)}")
    if s.guard is not None:
        parts.append(f"guard {X.to_text(s.guard.condition)} then {_branch(s.guard.branch)}")
    if s.retry is not None:
        every = f" every {X.operand_text(s.retry_every)}" if s.retry_every is not None else ""
        parts.append(f"retry {s.retry}{every}")
    return _leaf(" ".join(parts) + prov_text(s.provenance), s.span)


def _procedure(p: M.Procedure) -> Node:
    """pre, steps, post, in source order. Without positions, a `post` goes before the steps
    when the last step has no provenance: after it, `post` would read as that step's clause
    (newlines carry no meaning), so there it would not parse back to the same IR."""
    steps = [_step(s) for s in p.steps]
    pre = (_leaf(f"precondition {X.to_text(p.pre)}{prov_text(p.pre_provenance)}", p.pre_span)
           if p.pre is not None else None)
    post = (_leaf(f"result {X.to_text(p.post)}{prov_text(p.post_provenance)}", p.post_span)
            if p.post is not None else None)
    body = [n for n in (pre, *steps, post) if n is not None]
    if all(n.rng for n in body):
        body = _by_source(body)
    elif post is not None and p.steps and p.steps[-1].provenance is None:
        body = [n for n in (pre, post, *steps) if n is not None]
    return Node(f"procedure {p.name} {quote(p.title)}", body, prov_text(p.provenance),
                _span_rng(p.span))


def _safety(s: M.SafetyClause) -> str:
    forbid = ", ".join(X.pattern_text(p) for p in s.forbid)
    return f"safety {s.name}: when {X.to_text(s.trigger)} forbid {forbid}{prov_text(s.provenance)}"


def _parameter(p: M.Parameter) -> str:
    text = f"parameter {p.name}: {interval_text(p.interval)}{_unit(p.unit)}"
    if p.nominal is not None:
        text += f" nominal {X.operand_text(p.nominal)}"
    if p.tolerance is not None:
        text += f" tolerance {X.operand_text(p.tolerance)}"
    if p.applies_to is not None:
        text += f" for {p.applies_to}"
    if p.cue is not None:
        text += f" cue {quote(p.cue)}"
    return text + prov_text(p.provenance)


def _pattern_arg(e: Any) -> str:
    if not isinstance(e, X.Pattern):
        raise ValueError("cannot print a forbid/precedence rule without its action pattern")
    return X.pattern_text(e)


def _rule(r: M.Rule, source: str | None = None) -> str:
    a = r.args
    body = {
        "ltl": lambda: f" = {_as_written(r.formula, source) or r.formula}",
        "invariant": lambda: f": invariant {X.to_text(a[0])}",
        "forbid": lambda: f": forbid {_pattern_arg(a[0])} when {X.to_text(a[1])}",
        "precedence": lambda: f": require {X.to_text(a[0])} before {_pattern_arg(a[1])}",
        "precedence_first": lambda: (f": require {X.to_text(a[0])} before first "
                                     f"{_pattern_arg(a[1])}"),
        "response": lambda: f": after {X.to_text(a[0])} eventually {X.to_text(a[1])}",
        "response_within": lambda: (f": after {X.to_text(a[0])} within "
                                    f"{X.operand_text(r.within) if r.within else ''} {X.to_text(a[1])}"),
        "next": lambda: f": after {X.to_text(a[0])} next {X.to_text(a[1])}",
        "absence": lambda: f": after {X.to_text(a[0])} never {X.to_text(a[1])}",
    }[r.template]()
    return f"rule {r.name}{body}{prov_text(r.provenance)}"


def _as_written(f: ltlf.Formula, source: str | None) -> str | None:
    """A raw formula as its author wrote it (parentheses kept, white space folded): fmt lays
    out a spec, it does not rewrite what a rule says. None without the source."""
    span = getattr(f, "span", None)
    if source is None or span is None:
        return None
    lines = source.split("\n")
    if span.end_line > len(lines):
        return None
    if span.line == span.end_line:
        text = lines[span.line - 1][span.column - 1:span.end_column - 1]
    else:
        text = "\n".join([lines[span.line - 1][span.column - 1:],
                          *lines[span.line:span.end_line - 1],
                          lines[span.end_line - 1][:span.end_column - 1]])
    if "#" in text:  # a comment inside the formula: the tree's text, the comment kept apart
        return None
    text = " ".join(text.split())
    return re.sub(r"\(\s+", "(", re.sub(r"\s+([),])", r"\1", text)) or None


def _test(t: M.SpecTest, tree: Outline | None) -> Node:
    where = _subtrees(tree, "given", "test_steps", "test_run", "expect_accepted",
                      "expect_rejected")
    body: list[Node] = []
    if t.given:
        pairs = ", ".join(f"{k} = {X.operand_text(v)}" for k, v in t.given.items())
        body.append(_leaf(f"given {pairs}", rng=where.get("given")))
    if t.steps:
        steps = [_leaf(call_text(c), c.span) for c in t.steps]
        body.append(Node("steps", steps, rng=where.get("test_steps")))
    if t.run is not None:
        body.append(_leaf(f"run {t.run}", rng=where.get("test_run")))
    rng = where.get(f"expect_{t.expect}")
    if t.expect == "rejected" and t.expected:
        expected = [_leaf(f"{v.rule} at {v.step}", v.span) for v in t.expected]
        body.append(Node("expect rejected", expected, rng=rng))
    else:
        body.append(_leaf(f"expect {t.expect}", rng=rng))
    return Node(f"test {t.name}", body, rng=_span_rng(t.span))


def item_node(item: M.Item, tree: Outline | None = None, source: str | None = None) -> Node:
    """One device item (an IR item, or a parsed `title`/`include` marker) as a layout node;
    `tree` is its parse tree and `source` the file's text, when it comes from source."""
    rng = _tree_rng(tree)
    if isinstance(item, tuple):  # ("title", text) / ("include", path, span) from the parser
        return _leaf(f"{item[0]} {quote(item[1])}", rng=rng)
    if isinstance(item, M.Manual):
        return _leaf(f"manual {item.alias} {quote(item.path)}", item.span)
    builders = {
        M.Control: lambda: _control(item, tree),
        M.ActionRule: lambda: _action(item),
        M.AutoTransition: lambda: _auto(item),
        M.Fsm: lambda: _fsm(item, tree),
        M.Procedure: lambda: _procedure(item),
        M.SpecTest: lambda: _test(item, tree),
    }
    if type(item) in builders:
        return builders[type(item)]()
    texts = {
        M.StateVar: _state, M.SafetyClause: _safety, M.Parameter: _parameter,
        M.Rule: lambda r: _rule(r, source),
        M.Mode: lambda m: f"mode {m.name} = {X.to_text(m.predicate)}{prov_text(m.provenance)}",
        M.Relation: lambda r: (f"relation {r.source} {r.relation} {r.target}"
                               f"{prov_text(r.provenance)}"),
        M.Waiver: lambda w: f"waive{prov_text(w.provenance)} because {quote(w.reason)}",
    }
    return _leaf(texts[type(item)](item), item.span)


# ------------------------------------------------------------------ files and devices


def _finish(lines: Sequence[str]) -> str:
    return "\n".join(lines) + "\n" if lines else ""


def _block_node(block: DeviceBlock, tree: Outline | None, source: str) -> Node:
    item_trees: Iterable[Outline | None] = tree.children if tree is not None else ()
    trees = list(item_trees) + [None] * len(block.items)
    body = [item_node(item, t, source) for item, t in zip(block.items, trees, strict=False)]
    return Node(f"device {block.name}", body, rng=_span_rng(block.span))


def format_parsed(pf: ParsedFile) -> str:
    """The canonical text of a parsed file (which must have no syntax errors), with its
    comments and (single) blank lines put back."""
    if pf.diagnostics:
        raise ValueError(f"{pf.file} has syntax errors; it cannot be formatted")
    device_trees: list[Outline | None] = list(pf.outline)
    device_trees += [None] * len(pf.blocks)
    nodes = [_block_node(b, t, pf.text) for b, t in zip(pf.blocks, device_trees, strict=False)]
    tail = attach(nodes, pf.comments, pf.text)
    return _finish(render(nodes, tail))


_GROUPS = ("states", "controls", "actions", "autos", "modes", "fsms", "procedures", "safety",
           "parameters", "relations", "rules", "tests", "waivers")


def device_node(device: M.Device) -> Node:
    """A whole device as one block: header items, then each kind of item as a group."""
    body: list[Node] = []
    if device.title is not None:
        body.append(item_node(("title", device.title)))
    body.extend(item_node(m) for m in device.manuals)
    for group in _GROUPS:
        # A clause derived from an action's `only when` is printed inside the action.
        nodes = [item_node(i) for i in getattr(device, group)
                 if not getattr(i, "from_action", False)]
        if nodes and body:
            nodes[0].blank = True
        body.extend(nodes)
    return Node(f"device {device.name}", body)


def format_device(device: M.Device) -> str:
    """IR → spec text of one device (no comments; items grouped by kind)."""
    return _finish(render([device_node(device)]))


def format_spec(spec: M.Spec) -> str:
    """IR → spec text of every device, one block each."""
    nodes = [device_node(d) for d in spec.devices]
    for n in nodes[1:]:
        n.blank = True
    return _finish(render(nodes))
