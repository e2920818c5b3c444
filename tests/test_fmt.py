"""`fmt`: canonical layout that keeps meaning, comments and item order, idempotently.

The central property runs over generated specs (tests/strategies.py) laid out at random with
comments: the output parses to the same IR as the input (and as the generated IR), keeps
every comment in order, is a fixpoint, and is the canonical text of the IR once comments and
blank lines are set aside.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

from macoplanner.cli.fmt import format_text
from macoplanner.compiler.fmt.printer import format_device, format_parsed, format_spec
from macoplanner.grammar.diagnostics import SpecError
from macoplanner.grammar.loader import _merge, load_spec
from macoplanner.grammar.parser import ParsedFile, parse_source
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.compare import semantic_dump
from strategies import COMMENT_MARK, examples, spec_texts

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "tests" / "specs" / "example.maco"


def fmt(text: str) -> str:
    out, diags = format_text(text, "spec.maco")
    if out is None:
        raise SpecError(diags)
    return out


def _no_files(data):
    """Drop resolved paths (`file`, `files`): they depend on where the text was loaded from."""
    if isinstance(data, dict):
        return {k: _no_files(v) for k, v in data.items() if k not in ("file", "files")}
    if isinstance(data, list):
        return [_no_files(v) for v in data]
    return data


def devices_of(text: str | ParsedFile) -> list[dict]:
    """The IR of every device in a spec text, as the loader builds it, without spans or
    paths."""
    pf = parse_source(text, "spec.maco") if isinstance(text, str) else text
    assert not pf.diagnostics, pf.diagnostics
    return [_no_files(semantic_dump(_merge(b.name, [("spec.maco", b)]))) for b in pf.blocks]


def ir_of(spec: M.Spec) -> list[dict]:
    return [_no_files(semantic_dump(d)) for d in spec.devices]


def _code_lines(text: str) -> list[str]:
    """Non-blank lines with the generated comments taken out."""
    out = []
    for line in text.split("\n"):
        line = re.sub(rf"\s*{re.escape(COMMENT_MARK)}.*$", "", line)
        if line.strip():
            out.append(line)
    return out


def _tokens(text: str) -> list[str]:
    return " ".join(_code_lines(text)).replace("{}", "{ }").split()


# ------------------------------------------------------------------ the central property


@settings(max_examples=examples(2_000),  # a spec, two parses, two formats: ~12 ms each
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(spec_texts())
def test_fmt_keeps_meaning_and_comments_and_is_idempotent(case: tuple[M.Spec, str]) -> None:
    spec, text = case
    source = parse_source(text, "spec.maco")
    assert not source.diagnostics, source.diagnostics
    out = format_parsed(source)
    again = parse_source(out, "spec.maco")
    assert not again.diagnostics, (out, again.diagnostics)
    # Same meaning as the input, and as the IR the text was printed from.
    assert semantic_dump(again.blocks) == semantic_dump(source.blocks)
    assert devices_of(again) == ir_of(spec)
    # Every comment survives, in order.
    assert len(source.comments) == text.count(COMMENT_MARK)
    assert [c.text for c in again.comments] == [c.text for c in source.comments]
    # Idempotent, and canonical apart from comments and blank lines (a comment inside a
    # block keeps it from being printed on one line, hence the token comparison).
    assert format_parsed(again) == out
    canonical = format_spec(spec)
    if source.comments:
        assert _tokens(out) == _tokens(canonical)
    else:
        assert _code_lines(out) == _code_lines(canonical)


# ------------------------------------------------------------------ shipped specs


def _shipped() -> list[Path]:
    return sorted({EXAMPLE, *(ROOT / "specs").glob("**/*.maco"),
                   *(ROOT / "tests" / "specs").glob("**/*.maco")})


def test_the_example_is_canonical() -> None:
    text = EXAMPLE.read_text(encoding="utf-8")
    assert fmt(text) == text, "run `macoplanner fmt --write tests/specs/example.maco`"


@pytest.mark.parametrize("path", _shipped(), ids=lambda p: str(p.relative_to(ROOT)))
def test_shipped_specs_format_to_a_fixpoint_with_the_same_meaning(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    source = parse_source(text, str(path))
    if source.diagnostics:
        pytest.skip("a spec with syntax errors (a lint test case) is never formatted")
    out = fmt(text)
    again = parse_source(out, str(path))
    assert semantic_dump(again.blocks) == semantic_dump(source.blocks)
    assert [c.text for c in again.comments] == [c.text for c in source.comments]
    assert fmt(out) == out


def test_example_ir_prints_back_to_itself() -> None:
    spec = load_spec([EXAMPLE]).spec
    printed = format_device(spec.devices[0])
    assert devices_of(printed) == ir_of(spec)
    assert fmt(printed) == printed


# ------------------------------------------------------------------ layout decisions


def test_layout_is_normalized() -> None:
    src = (
        'device d{title   "a\\"b\\\\c"  manual m "x.md"\n'
        "state s : enum{ A ,B,}=A @m:3-3\n"
        "state n: number Hz [0.50, 10.0] = 007 Hz\n"
        "mode M=((s==A))&(s!=B & (n>1 Hz))\n"
        "rule r:invariant !(s == A)->(n < 2 Hz -> s == B)\n"
        "}"
    )
    assert fmt(src) == (
        "device d {\n"
        '  title "a\\"b\\\\c"\n'
        '  manual m "x.md"\n'
        "  state s: enum {A, B} = A @m:3\n"
        "  state n: number Hz [0.5, 10] = 7 Hz\n"
        "  mode M = s == A & s != B & n > 1 Hz\n"
        "  rule r: invariant !(s == A) -> n < 2 Hz -> s == B\n"
        "}\n"
    )


def test_blocks_with_one_short_child_stay_on_one_line() -> None:
    src = (
        "device d {\n"
        "  state v: number Hz [0, 60]\n"
        "  control K: knob [0, 60] Hz {\n    bind v\n  }\n"
        "  control L: led { lit when v > 1 Hz  size 5 mm }\n"
        "  action rotate(K, *) {\n    set v = $value\n  }\n"
        "  test t { expect accepted }\n"
        "}\n"
    )
    assert fmt(src) == (
        "device d {\n"
        "  state v: number Hz [0, 60]\n"
        "  control K: knob [0, 60] Hz { bind v }\n"
        "  control L: led {\n    size 5 mm\n    lit when v > 1 Hz\n  }\n"
        "  action rotate(K, *) { set v = $value }\n"
        "  test t {\n    expect accepted\n  }\n"
        "}\n"
    )


def test_a_long_one_child_block_is_expanded() -> None:
    cond = " & ".join(f"v_{i} == ON" for i in range(12))
    out = fmt(f"device d {{ action press(B) {{ requires {cond} }} }}")
    assert out.split("\n")[1:4] == ["  action press(B) {", f"    requires {cond}", "  }"]


def test_size_and_shape() -> None:
    src = (
        "device d {\n"
        "  control A: button { size 18 x 18 mm  shape round }\n"
        "  control B: button { shape rect  size 10 mm }\n"
        "  control C: button { size 10 mm  shape lever }\n"
        "  control D: button { size 4 x 4 }\n"
        "}\n"
    )
    out = fmt(src)
    assert "control A: button { size 18 mm }" in out
    assert "control B: button {\n    size 10 mm\n    shape rect\n  }" in out
    assert "control C: button {\n    size 10 mm\n    shape lever\n  }" in out
    assert "control D: button { size 4 x 4 }" in out


def test_raw_formulas_keep_the_authors_parentheses() -> None:
    """fmt lays a rule out; what the formula says, and how its author grouped it, stays."""
    src = ("device d {\n  rule r =   G( a ->  X  b )   @m:1 \"q\"\n  rule s = F(c)   # later\n"
           "  rule t = G((a & b) ->\n      (c | d))\n}\n")
    assert fmt(src) == (
        "device d {\n"
        '  rule r = G(a -> X b) @m:1 "q"\n'
        "  rule s = F(c)  # later\n"
        "  rule t = G((a & b) -> (c | d))\n"
        "}\n"
    )


def test_a_comment_inside_a_formula_is_not_folded_into_it() -> None:
    src = "device d {\n  rule t = G((a & b) ->  # why\n      (c | d))\n}\n"
    out = fmt(src)
    assert "# why" in out
    assert fmt(out) == out  # still one rule that parses, and a fixpoint
    assert "G(a & b -> c | d)" in out


def test_a_spec_built_in_memory_prints_its_formulas_from_the_tree() -> None:
    from macoplanner.compiler.fmt.printer import format_spec
    from macoplanner.grammar.loader import load_spec

    spec = load_spec([str(ROOT / "tests" / "specs" / "example.maco")]).spec
    text = format_spec(spec)
    for r in spec.devices[0].rules:
        if r.template == "ltl":
            assert f"rule {r.name} = {r.formula}" in text


def test_tests_get_an_explicit_expectation_and_canonical_clause_order() -> None:
    src = "device d { test t { expect rejected { r at 2 q at 1 } steps { press(B) wait(5 s) } "
    src += "given a = ON, b = 3 s } test u {} }"
    assert fmt(src) == (
        "device d {\n"
        "  test t {\n"
        "    given a = ON, b = 3 s\n"
        "    steps {\n      press(B)\n      wait(5 s)\n    }\n"
        "    expect rejected {\n      r at 2\n      q at 1\n    }\n"
        "  }\n"
        "  test u {\n    expect accepted\n  }\n"
        "}\n"
    )


def test_procedure_and_action_items_keep_their_order() -> None:
    src = (
        "device d {\n"
        '  procedure P "t" { step 1: press(B) post a @m:1  precondition b  step 2: wait(1 s) }\n'
        "  action press(B) { set x = 1  requires y  set z = 2 }\n"
        "}\n"
    )
    assert fmt(src) == (
        "device d {\n"
        '  procedure P "t" {\n'
        "    step 1: press(B) post a @m:1\n"
        "    precondition b\n"
        "    step 2: wait(1 s)\n"
        "  }\n"
        "  action press(B) {\n    set x = 1\n    requires y\n    set z = 2\n  }\n"
        "}\n"
    )


# ------------------------------------------------------------------ comments and blank lines


def test_comments_are_reattached() -> None:
    src = (
        "# file header\n"
        "\n"
        "device d {   # the panel\n"
        "  # states\n"
        "  state a: bool  # trailing\n"
        "\n"
        "\n"
        "\n"
        "      # about B\n"
        "  control B: button {\n"
        "    # where it is\n"
        "    at 1, 2 mm   # top left\n"
        "    label \"B\"\n"
        "    # nothing after\n"
        "  } @m:1  # after prov\n"
        "  test t {\n"
        "    # inputs\n"
        "    given a = true\n"
        "    steps {  # the plan\n"
        "      press(B) # one\n"
        "    }\n"
        "  }\n"
        "  # end of device\n"
        "}\n"
        "# end of file\n"
    )
    assert fmt(src) == (
        "# file header\n"
        "\n"
        "device d {  # the panel\n"
        "  # states\n"
        "  state a: bool  # trailing\n"
        "\n"
        "  # about B\n"
        "  control B: button {\n"
        '    label "B"\n'
        "    # where it is\n"
        "    at 1, 2 mm  # top left\n"
        "    # nothing after\n"
        "  } @m:1  # after prov\n"
        "  test t {\n"
        "    # inputs\n"
        "    given a = true\n"
        "    steps {  # the plan\n"
        "      press(B)  # one\n"
        "    }\n"
        "    expect accepted\n"
        "  }\n"
        "  # end of device\n"
        "}\n"
        "# end of file\n"
    )


def test_comments_inside_a_one_line_statement_move_before_it() -> None:
    src = "device d {\n  mode M = a   # first\n    & b  # second\n  state a: bool\n}\n"
    assert fmt(src) == (
        "device d {\n  # first\n  mode M = a & b  # second\n  state a: bool\n}\n"
    )


def test_a_comment_on_a_compact_line_keeps_it_compact() -> None:
    src = "device d {\n  action wait { set t += $seconds }  # timer\n}\n"
    assert fmt(src) == src


def test_hash_in_strings_is_no_comment() -> None:
    src = 'device d {\n  title "# not a comment"  # a comment\n}\n'
    assert fmt(src) == src


def test_empty_and_comment_only_files() -> None:
    assert fmt("") == ""
    assert fmt("\n\n") == ""
    assert fmt("  # only a comment\n\n# and another") == "# only a comment\n\n# and another\n"


def test_syntax_errors_are_reported_not_formatted() -> None:
    out, diags = format_text("device d { state a: }", "bad.maco")
    assert out is None and diags and diags[0].code == "E001"


def test_printing_the_ir_of_several_devices() -> None:
    spec = M.Spec(devices=(M.Device(name="a"), M.Device(name="b", title="B")))
    assert format_spec(spec) == 'device a {}\n\ndevice b {\n  title "B"\n}\n'


def test_several_blocks_includes_and_comments_between_them() -> None:
    src = (
        "device a { include \"more.maco\"   # the rest\n"
        "}   # end of a\n\n\n"
        "# about b\n"
        "device b\n"
        "# between name and brace\n"
        "{ title \"B\" }\n"
    )
    assert fmt(src) == (
        "device a {\n"
        '  include "more.maco"  # the rest\n'
        "}  # end of a\n"
        "\n"
        "# about b\n"
        "device b {\n"
        "  # between name and brace\n"
        '  title "B"\n'
        "}\n"
    )


def test_the_shipped_specs_are_formatted(capsys: pytest.CaptureFixture[str]) -> None:
    """`make demo` runs `fmt --check specs/`: a change to fmt must keep the specs a fixpoint."""
    from macoplanner.cli import main

    assert main(["fmt", "--check", str(ROOT / "specs")]) == 0, capsys.readouterr().out
