"""The translation scales with the automaton, not with the atoms: until chains to n = 64.

`u0 U (u1 U (... U un))` has n + 2 minimal states (MONA agrees for small n, see
`test_ltlf_bench.py`), but treating the closure values as independent gives it 2^n + 1 raw
residuals. Translating the chains in increasing n and asserting that the *raw* automaton is
already minimal guards against that path without timing anything: such a translation fails
at n = 2 instead of hanging at n = 20.
"""

from __future__ import annotations

import functools

from hypothesis import given
from hypothesis import strategies as st

from bench_support import load_benchmark
from macoplanner.compiler.ltlf.dfa import DFA, compile_dfa
from macoplanner.compiler.ltlf.reference import holds
from macoplanner.compiler.ltlf.translate import translate
from macoplanner.grammar.ltlf import parse_formula

TOP = 64
until = load_benchmark("ltlf_bench").until


@functools.cache
def _chains() -> tuple[DFA, ...]:
    """The minimal DFAs of the chains n = 1..TOP, each checked to be minimal when raw."""
    out = []
    for n in range(1, TOP + 1):
        f = parse_formula(until(n))
        raw = len(translate(f).roots)
        assert raw == n + 2, f"{n} untils: {raw} raw states, not {n + 2}"
        out.append(compile_dfa(f))
    return tuple(out)


def test_until_chains_to_64_have_n_plus_2_states() -> None:
    for n, d in enumerate(_chains(), 1):
        assert d.num_states == n + 2, n
        assert len(d.accepting) == 1 and sum(map(d.is_dead, range(d.num_states))) == 1


@given(st.data())
def test_until_chains_agree_with_the_reference(data: st.DataObject) -> None:
    d = _chains()[data.draw(st.integers(0, TOP - 1), label="n - 1")]
    n = len(d.atoms) - 1
    # letters with few atoms, so that traces often stay inside the chain for a while; short
    # enough for the textbook evaluator (quadratic in the trace per until) at 10,000 examples
    # (a letter is two drawn indices, -1 for none: cheaper to draw than a set strategy)
    pair = st.tuples(st.integers(-1, n), st.integers(-1, n))
    drawn = data.draw(st.lists(pair, min_size=1, max_size=min(n + 3, 12)), label="trace")
    trace = [frozenset(f"u{i}" for i in p if i >= 0) for p in drawn]
    assert d.accepts(trace) == holds(d.formula, trace)  # type: ignore[arg-type]
