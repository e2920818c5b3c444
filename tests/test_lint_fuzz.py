"""No input makes lint crash: random text and mutated specs always give exit 0, 1 or 2.

`run_lint` is called directly, so an internal error surfaces as the exception itself (the CLI
would turn it into exit 3) and hypothesis shrinks it to a minimal spec.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import io
import re
import shutil
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from macoplanner.cli.lint import run_lint

SPECS = Path(__file__).parent / "specs"
EXAMPLE = (SPECS / "example.maco").read_text()
FIXTURES = [p.read_text() for p in sorted((SPECS / "lint").glob("*.maco"))]
TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|-?\d+(?:\.\d+)?|\"[^\"\n]*\"|\S")
WORKDIR = Path(tempfile.mkdtemp(prefix="lint-fuzz-"))
atexit.register(shutil.rmtree, WORKDIR, ignore_errors=True)
shutil.copy(SPECS / "example.md", WORKDIR / "example.md")
shutil.copy(SPECS / "lint" / "manual.md", WORKDIR / "manual.md")

VOCAB = sorted({t for text in [EXAMPLE, *FIXTURES] for t in TOKEN.findall(text)})
SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def lint_text(text: str, fmt: str = "human") -> int:
    path = WORKDIR / "fuzz.maco"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    args = argparse.Namespace(paths=[str(path)], format=fmt, fail_level="warning",
                              summary=True, explain=None, no_semantic=False)
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return run_lint(args)


@st.composite
def mutated(draw: st.DrawFn) -> str:
    """A shipped spec with a few token-level edits: deletions, duplications, swaps and
    replacements by other tokens of the language (names, values, units, keywords)."""
    base = draw(st.sampled_from([EXAMPLE, *FIXTURES]))
    tokens = [(m.start(), m.end()) for m in TOKEN.finditer(base)]
    text = base
    for _ in range(draw(st.integers(1, 4))):
        tokens = [(m.start(), m.end()) for m in TOKEN.finditer(text)]
        if not tokens:
            break
        a, b = tokens[draw(st.integers(0, len(tokens) - 1))]
        op = draw(st.sampled_from(["delete", "replace", "duplicate", "insert"]))
        if op == "delete":
            text = text[:a] + text[b:]
        elif op == "replace":
            text = text[:a] + draw(st.sampled_from(VOCAB)) + text[b:]
        elif op == "duplicate":
            text = text[:b] + " " + text[a:b] + text[b:]
        else:
            text = text[:a] + draw(st.text(max_size=6)) + text[a:]
    return text


@SETTINGS
@given(mutated())
def test_mutated_specs_never_crash(text: str) -> None:
    assert lint_text(text) in (0, 1, 2)


@SETTINGS
@given(st.text(max_size=300))
def test_random_text_never_crashes(text: str) -> None:
    assert lint_text(text) in (0, 1, 2)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.lists(st.sampled_from(VOCAB), max_size=60).map(" ".join))
def test_token_soup_never_crashes(text: str) -> None:
    assert lint_text("device d {\n" + text + "\n}\n", fmt="sarif") in (0, 1, 2)


# ------------------------------------------------------------------ grammar-shaped specs
# Statements of every kind over a tiny pool of names, so that names collide, resolve to the
# wrong kind, or not at all; these reach every static check, not just the parser.

NAMES = st.sampled_from(["a", "b", "c", "M1", "M2", "B1", "K1"])
VALUES = st.sampled_from(["ON", "OFF", "X", "M1"])
UNITS = st.sampled_from(["s", "min", "mm", "cm", "degC", "K", "Hz", "%", "deg", "foo", ""])
KINDS = st.sampled_from(["button", "switch", "selector", "keyswitch", "knob", "led", "estop",
                         "display", "sensor", "bogus"])
NUMS = st.sampled_from(["-1", "0", "5", "20.5", "300", "86400"])
RELS = st.sampled_from(["left_of", "part_of", "uses", "bogus"])
CMPS = st.sampled_from(["==", "!=", "<", ">="])


@st.composite
def quantity(draw: st.DrawFn) -> str:
    return f"{draw(NUMS)} {draw(UNITS)}".rstrip()


@st.composite
def pattern(draw: st.DrawFn) -> str:
    n, v, k = draw(NAMES), draw(VALUES), draw(KINDS)
    return draw(st.sampled_from([f"press({n})", f"toggle({n}, {v})", f"rotate({n}, *)",
                                 f"press(any {k})", "wait", f"toggle(*, {v})",
                                 f"rotate({n}, {draw(quantity())})", f"move_to({n})"]))


def expr(depth: int = 2) -> st.SearchStrategy[str]:
    atom = st.one_of(
        st.builds(lambda n, op, v: f"{n} {op} {v}", NAMES, CMPS,
                  st.one_of(VALUES, quantity(), st.just("true"), NAMES,
                            st.just("$value"), st.just("$bogus"))),
        NAMES, pattern(), st.just("true"))
    if depth == 0:
        return atom
    sub = expr(depth - 1)
    return st.one_of(atom, st.builds(lambda a: f"!{a}", sub),
                     st.builds(lambda a, b: f"({a} & {b})", sub, sub),
                     st.builds(lambda a, b: f"{a} | {b}", sub, sub),
                     st.builds(lambda a, b: f"({a} -> {b})", sub, sub))


EXPR = expr()
EXPR1 = expr(1)


@st.composite
def call(draw: st.DrawFn) -> str:
    n, v = draw(NAMES), draw(VALUES)
    kind = draw(st.integers(0, 6))
    if kind == 5:
        return f"verify({draw(EXPR1)})"
    if kind == 6:
        return f"wait({draw(quantity())})"
    if kind == 4:
        return f"rotate({n}, {draw(st.one_of(quantity(), VALUES))})"
    return [f"press({n})", f"toggle({n}, {v})", f"move_to({n})", f"rotate({n}, {v})"][kind]


TEMPLATES: list[str] = [
    "state {n}: enum {{{v}, {w}}} = {v}",
    "state {n}: number {u} [{x}, {y}] = {q}",
    "state {n}: bool = {lit}",
    "control {n}: {k} {{{v}, {w}}} {{ bind {m} default {v} at {x}, {y} {u} size {x} mm }}",
    "control {n}: {k} [{x}, {y}] {u} {{ bind {m} shows {m} }}",
    "control {n}: {k} {{ lit when {e} at {x}, {y} mm size {y} x {x} {u} }}",
    "action {p} {{ requires {e} set {n} = {lit} set {m} += {q} when {f} }}",
    "auto {n} when {e} {{ set {m} = $value }}",
    "mode {n} = {e}",
    "fsm {n} {{ initial {m} transition {m}, {n} -> {o} on {p} when {e} }}",
    'procedure {n} "t" {{ pre {e} step {x}: {c} guard {f} then goto {y} '
    "step 1: {c} retry 2 every {q} }}",
    "safety {n}: when {e} forbid {p}, {p}",
    "parameter {n}: [{x}, {y}] {u} nominal {q} tolerance {q} for {m}",
    "relation {n} {r} {m}",
    "rule {n} = G({e} -> F {f})",
    "rule {n} = {e} U",
    "rule {n}: after {e} never {f}",
    "rule {n}: forbid {p} when {e}",
    "test {n} {{ given {m} = {lit} steps {{ {c} }} expect rejected {{ {o} at {y} }} }}",
    "test {n} {{ run {m} expect accepted }}",
]
PROVENANCE = st.sampled_from(["", "@m:1", "@m:2-1", "@m:0", "@x:1", '@m:1 "off or on"',
                              '@m:1 "nope"', "@m:99"])


@st.composite
def statement(draw: st.DrawFn) -> str:
    """One statement: a template whose holes are drawn only when the template has them."""
    template = draw(st.sampled_from(TEMPLATES))
    holes = {"n": NAMES, "m": NAMES, "o": NAMES, "v": VALUES, "w": VALUES, "x": NUMS,
             "y": NUMS, "u": UNITS, "k": KINDS, "r": RELS, "q": quantity(), "e": EXPR,
             "f": EXPR, "p": pattern(), "c": call(),
             "lit": st.one_of(VALUES, quantity(), st.just("true"))}
    fill = {h: draw(strat) for h, strat in holes.items() if "{" + h + "}" in template}
    line = template.format(**fill)
    return line if line.startswith("test") else f"{line} {draw(PROVENANCE)}"


@settings(max_examples=200, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(statement(), min_size=1, max_size=12))
def test_generated_specs_never_crash(statements: list[str]) -> None:
    text = 'device d {\n  manual m "manual.md"\n  ' + "\n  ".join(statements) + "\n}\n"
    assert lint_text(text, fmt="json") in (0, 1, 2)
