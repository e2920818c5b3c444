"""Our DFAs against MONA (via ltlf2dfa) and flloat on random future-only formulas."""

from __future__ import annotations

import functools

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from macoplanner.compiler.ltlf import mona
from macoplanner.compiler.ltlf.dfa import compile_dfa
from macoplanner.compiler.ltlf.reference import holds
from macoplanner.grammar.ltlf import parse_formula
from macoplanner.ir_schema.ltlf import Formula
from test_ltlf_strategies import formulas, traces

pytest.importorskip("ltlf2dfa", reason="ltlf2dfa (extra `ltl-ref`) is not installed")
needs_mona = pytest.mark.skipif(not mona.available(),
                                reason="the `mona` binary is not installed (make test installs it)")

# Each MONA example spawns a process (~5 ms), and flloat evaluates without memoisation: slower
# than hypothesis expects, but they too run the profile's full count (10,000 under "ci").
_SLOW = settings(suppress_health_check=[HealthCheck.too_slow])

future = formulas(max_depth=4, past=False)


@needs_mona
@_SLOW
@given(future, st.lists(traces(max_size=8), min_size=1, max_size=5))
def test_mona_agrees_on_acceptance_dead_states_and_size(f: Formula, ts: list) -> None:
    ours = compile_dfa(f)
    theirs = mona.compile_with_mona(f)
    assert ours.num_states <= theirs.trace_states <= ours.num_states + 1
    for t in ts:
        expected = holds(f, t)
        assert ours.accepts(t) == theirs.accepts(t) == expected
        for s, m in zip(ours.run(t), theirs.run(t), strict=True):
            assert ours.is_dead(s) == theirs.is_dead(m)


@needs_mona
@pytest.mark.parametrize(("text", "mona_states"), [
    ("G a", 3), ("a", 4), ("X a", 5), ("WX a", 5), ("F a", 3), ("false", 1),
    ("G(p0 -> X q0) & G(p1 -> X q1)", 6), ("F(a & X F b)", 4), ("!b U a", 4),
])
def test_sizes_match_mona(text: str, mona_states: int) -> None:
    """MONA's count includes its leading-letter state 0 (merged into the sink when the
    formula is unsatisfiable); ours never exceeds MONA's trace automaton."""
    f = parse_formula(text)
    m = mona.compile_with_mona(f)
    assert m.num_states == mona_states
    assert compile_dfa(f).num_states <= m.trace_states


def test_weak_until_is_expanded_for_ltlf2dfa() -> None:
    names: dict[str, str] = {}
    text = mona.to_ltlf2dfa(parse_formula("press(B) W load == OFF"), names)
    assert text == "((p0) U (p1)) | G(p0)"
    assert names == {"press(B)": "p0", "load == OFF": "p1"}
    with pytest.raises(ValueError):
        mona.to_ltlf2dfa(parse_formula("Y a"), {})


@functools.cache
def _flloat_parser():
    from flloat.parser.ltlf import LTLfParser

    return LTLfParser()


def _flloat(f: Formula):
    names: dict[str, str] = {}
    return _flloat_parser()(mona.to_ltlf2dfa(f, names)), names


@_SLOW
@given(future, st.lists(traces(max_size=6), min_size=1, max_size=4))
def test_flloat_truth_agrees(f: Formula, ts: list) -> None:
    pytest.importorskip("flloat")
    g, names = _flloat(f)
    d = compile_dfa(f)
    for t in ts:
        interp = [{names[a]: True for a in letter if a in names} for letter in t]
        assert g.truth(interp, 0) == d.accepts(t) == holds(f, t)
