"""The DFA path against the reference evaluator, and the DFA's own contract.

Random formulas mix future and past operators (depth <= 6, <= 4 atoms); traces have 1..12
positions. Every property compares against `reference.holds`, which shares no code with the
automata.
"""

from __future__ import annotations

import itertools
from collections import deque

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from macoplanner.compiler.ltlf import ast
from macoplanner.compiler.ltlf.ast import (
    Always,
    And,
    Atom,
    Bottom,
    Eventually,
    Formula,
    Historically,
    Iff,
    Implies,
    Next,
    Not,
    Once,
    Or,
    Release,
    Since,
    Top,
    Until,
    WeakNext,
    WeakUntil,
    Yesterday,
)
from macoplanner.compiler.ltlf.dfa import (
    DFA,
    compile_dfa,
    distinguishing_trace,
    equivalent,
    includes,
    inclusion_counterexample,
)
from macoplanner.compiler.ltlf.parser import parse_formula
from macoplanner.compiler.ltlf.product import ProductRunner, product
from macoplanner.compiler.ltlf.reference import holds
from test_ltlf_strategies import ATOMS, formulas, letters, traces

LAST = WeakNext(Bottom())  # holds exactly at the last position


def _forward_doomed(d: DFA, s: int) -> bool:
    """No accepting state reachable from s (forward search; independent of d.is_dead)."""
    seen, q = {s}, deque([s])
    while q:
        x = q.popleft()
        if x in d.accepting:
            return False
        for y in d.successors(x):
            if y not in seen:
                seen.add(y)
                q.append(y)
    return True


def _brute_earliest(d: DFA, trace: list[frozenset[str]], accepted: bool) -> int | None:
    s = d.initial
    for i, letter in enumerate(trace):
        s = d.step(s, letter)
        if _forward_doomed(d, s):
            return i
    return None if accepted else len(trace) - 1


# ------------------------------------------------------------------ against the reference


@given(formulas(), st.lists(traces(), min_size=1, max_size=4))
def test_dfa_agrees_with_reference(f: Formula, ts: list[list[frozenset[str]]]) -> None:
    d = compile_dfa(f)
    for t in ts:
        expected = holds(f, t)
        assert d.accepts(t) == expected
        ev = d.earliest_violation(t)
        assert (ev is None) == expected
        assert ev == _brute_earliest(d, t, expected)


SMALL = ("a", "b")
_SMALL_LETTERS = [frozenset(s) for r in range(3) for s in itertools.combinations(SMALL, r)]


def _extensions(max_len: int):
    for n in range(max_len + 1):
        yield from itertools.product(_SMALL_LETTERS, repeat=n)


@given(formulas(max_depth=4, atoms=SMALL), traces(SMALL, max_size=4))
def test_doomed_prefixes_agree_with_exhaustive_extension(f: Formula, t: list) -> None:
    """A prefix is doomed iff no extension is accepted; the reference decides the extensions
    up to length 3, and the DFA's shortest accepting extension says when that is complete."""
    d = compile_dfa(f)
    bound = 3
    for i in range(len(t)):
        prefix = t[: i + 1]
        s = d.initial
        for letter in prefix:
            s = d.step(s, letter)
        ref_alive = any(holds(f, prefix + list(ext)) for ext in _extensions(bound))
        if d.is_dead(s):
            assert not ref_alive
        else:
            need = _shortest_extension(d, s)
            assert need is not None
            if need <= bound:
                assert ref_alive


def _shortest_extension(d: DFA, s: int) -> int | None:
    dist = {s: 0}
    q = deque([s])
    while q:
        x = q.popleft()
        if x in d.accepting:
            return dist[x]
        for y in d.successors(x):
            if y not in dist:
                dist[y] = dist[x] + 1
                q.append(y)
    return None


@given(formulas(max_depth=5))
def test_dead_states_are_exactly_those_without_accepting_continuation(f: Formula) -> None:
    d = compile_dfa(f)
    for s in range(d.num_states):
        assert d.is_dead(s) == _forward_doomed(d, s)
    # minimal and complete: at most one dead state; every state reachable
    assert sum(d.is_dead(s) for s in range(d.num_states)) <= 1
    reach = {d.initial}
    q = deque(reach)
    while q:
        for y in d.successors(q.popleft()):
            if y not in reach:
                reach.add(y)
                q.append(y)
    assert reach == set(range(d.num_states))


@given(formulas(max_depth=5), st.lists(letters(), min_size=1, max_size=6))
def test_step_paths_agree(f: Formula, t: list[frozenset[str]]) -> None:
    d = compile_dfa(f)
    fast = d.compiled_step()
    s1 = s2 = s3 = d.initial
    for letter in t:
        s1 = d.step(s1, letter)
        s2 = fast(s2, letter)
        s3 = d.step(s3, set(letter) | {"zz_not_an_atom"})  # unhashable, extra atoms ignored
        assert s1 == s2 == s3
    assert d.run(t)[-1] == s1


# ------------------------------------------------------------------ canonical minimal DFAs

phi, psi = formulas(max_depth=3), formulas(max_depth=3)

EQUIVALENCES = [
    ("G p = !F !p", lambda p, q: (Always(p), Not(Eventually(Not(p))))),
    ("F p = true U p", lambda p, q: (Eventually(p), Until(Top(), p))),
    ("G p = false R p", lambda p, q: (Always(p), Release(Bottom(), p))),
    ("U expansion", lambda p, q: (Until(p, q), Or(q, And(p, Next(Until(p, q)))))),
    ("R expansion", lambda p, q: (Release(p, q), And(q, Or(p, WeakNext(Release(p, q)))))),
    ("!X p = WX !p", lambda p, q: (Not(Next(p)), WeakNext(Not(p)))),
    ("WX p = X p | last", lambda p, q: (WeakNext(p), Or(Next(p), LAST))),
    ("W = U | G", lambda p, q: (WeakUntil(p, q), Or(Until(p, q), Always(p)))),
    ("W = R", lambda p, q: (WeakUntil(p, q), Release(q, Or(p, q)))),
    ("R = !(!U!)", lambda p, q: (Release(p, q), Not(Until(Not(p), Not(q))))),
    ("O p = true S p", lambda p, q: (Once(p), Since(Top(), p))),
    ("H p = !O !p", lambda p, q: (Historically(p), Not(Once(Not(p))))),
    ("S expansion", lambda p, q: (Since(p, q), Or(q, And(p, Yesterday(Since(p, q)))))),
    ("X distributes", lambda p, q: (Next(And(p, q)), And(Next(p), Next(q)))),
    ("F F p = F p", lambda p, q: (Eventually(Eventually(p)), Eventually(p))),
    ("G G p = G p", lambda p, q: (Always(Always(p)), Always(p))),
    ("de Morgan", lambda p, q: (Not(And(p, q)), Or(Not(p), Not(q)))),
    ("iff", lambda p, q: (Iff(p, q), And(Implies(p, q), Implies(q, p)))),
    ("WX at the last step", lambda p, q: (And(LAST, WeakNext(p)), LAST)),
    ("X at the last step", lambda p, q: (And(LAST, Next(p)), Bottom())),
    ("F reaches the end", lambda p, q: (Eventually(And(LAST, p)), Eventually(And(LAST, p)))),
    ("Y at the start", lambda p, q: (Yesterday(p), Bottom())),
    ("G F last", lambda p, q: (Eventually(LAST), Top())),
]


@pytest.mark.parametrize(("name", "build"), EQUIVALENCES, ids=[e[0] for e in EQUIVALENCES])
@given(p=phi, q=psi)
@settings(max_examples=max(50, settings().max_examples // 20))
def test_known_equivalences_give_identical_minimal_dfas(name: str, build, p: Formula,
                                                        q: Formula) -> None:
    f, g = build(p, q)
    df, dg = compile_dfa(f), compile_dfa(g)
    assert df.num_states == dg.num_states
    assert df.structure() == dg.structure()
    assert equivalent(df, dg)


@given(formulas(max_depth=4), formulas(max_depth=4))
def test_equivalence_checks_match_structure(f: Formula, g: Formula) -> None:
    df, dg = compile_dfa(f), compile_dfa(g)
    t = distinguishing_trace(df, dg)
    assert (t is None) == (df.structure() == dg.structure())
    if t is not None:
        assert df.accepts(t) != dg.accepts(t)
        assert holds(f, t) != holds(g, t)


@given(formulas(max_depth=4), formulas(max_depth=4), st.lists(traces(), max_size=3))
def test_inclusion_counterexamples(f: Formula, g: Formula, ts: list) -> None:
    df, dg = compile_dfa(f), compile_dfa(g)
    cex = inclusion_counterexample(df, dg)
    if cex is None:
        assert includes(dg, df) and dg.includes(df)
        for t in ts:
            assert not holds(f, t) or holds(g, t)
    else:
        assert len(cex) >= 1
        assert holds(f, cex) and not holds(g, cex)
        assert not includes(dg, df)
    # L(f & g) is within both
    both = compile_dfa(And(f, g))
    assert df.includes(both) and dg.includes(both)


@given(formulas())
def test_witness_emptiness_universality(f: Formula) -> None:
    d = compile_dfa(f)
    w = d.shortest_witness()
    assert (w is None) == d.is_empty()
    if w is not None:
        assert len(w) >= 1 and d.accepts(w) and holds(f, w)
    assert d.is_universal() == compile_dfa(Not(f)).is_empty()
    if d.is_universal():
        assert compile_dfa(f).structure() == compile_dfa(Top()).structure()


@given(formulas(max_depth=4, atoms=SMALL))
def test_witness_is_shortest(f: Formula) -> None:
    d = compile_dfa(f)
    w = d.shortest_witness()
    if w is None or len(w) > 3:
        return
    for n in range(1, len(w)):
        for t in itertools.product(_SMALL_LETTERS, repeat=n):
            assert not holds(f, list(t))


@given(formulas(max_depth=5))
def test_dfa_depends_on_exactly_its_atoms(f: Formula) -> None:
    d = compile_dfa(f)
    assert d.atoms <= ast.atoms(f)
    for s in range(d.num_states):
        guards = d.guards(s)
        total = d.bdd.false
        for g in guards.values():
            assert g != d.bdd.false
            assert (total & g) == d.bdd.false  # disjoint
            total = total | g
            assert set(g.support) <= d.atoms
        assert total == d.bdd.true  # complete


# ------------------------------------------------------------------ products


@given(formulas(max_depth=4), formulas(max_depth=4))
@settings(max_examples=max(100, settings().max_examples // 4))
def test_conjunction_is_the_product(f: Formula, g: Formula) -> None:
    df, dg = compile_dfa(f), compile_dfa(g)
    assert compile_dfa(And(f, g)).structure() == product([df, dg], "and").to_dfa().structure()
    assert compile_dfa(Or(f, g)).structure() == product([df, dg], "or").to_dfa().structure()


@given(st.lists(formulas(max_depth=4), min_size=1, max_size=6),
       st.lists(traces(), min_size=1, max_size=3))
def test_lazy_product_and_runner_agree_with_reference(fs: list[Formula], ts: list) -> None:
    dfas = [compile_dfa(f) for f in fs]
    conj = product(dfas, "and")
    disj = product(dfas, "or")
    runner = ProductRunner(dfas)
    for t in ts:
        verdicts = [holds(f, t) for f in fs]
        assert conj.accepts(t) == all(verdicts)
        assert disj.accepts(t) == any(verdicts)
        got = runner.run(t)
        assert got == [d.earliest_violation(t) for d in dfas]
        deaths = [i for i, d in enumerate(dfas) if d.is_dead(d.run(t)[-1])]
        if deaths:
            first = min(runner.dead_at[i] for i in deaths)
            assert runner.first_dead == [i for i in deaths if runner.dead_at[i] == first]
        else:
            assert runner.first_dead is None
        # exact deadness of the product: doomed iff the conjunction formula is doomed there
        whole = compile_dfa(_conj(fs))
        assert conj.earliest_violation(t) == whole.earliest_violation(t)
    w = conj.shortest_witness()
    assert (w is None) == compile_dfa(_conj(fs)).is_empty()
    if w is not None:
        assert all(holds(f, w) for f in fs)


def _conj(fs: list[Formula]) -> Formula:
    out = fs[0]
    for f in fs[1:]:
        out = And(out, f)
    return out


def test_product_over_dozens_of_rules_is_lazy() -> None:
    rules = [compile_dfa(f"G(p{i} -> X q{i})") for i in range(40)]
    prod = product(rules, "and")
    s = prod.initial
    trace = [frozenset({f"p{i}", f"q{i - 1}"}) for i in range(1, 40)]
    for letter in trace:
        s = prod.step(s, letter)
    assert not prod.is_dead(s)
    assert prod.explored <= len(trace) + 2
    runner = ProductRunner(rules)
    bad = [frozenset({"p3"}), frozenset()]
    assert runner.run(bad)[3] == 1 and runner.first_dead == [3]


# ------------------------------------------------------------------ the contract in examples


def test_sizes_of_familiar_formulas() -> None:
    sizes = {"true": 1, "false": 1, "a": 3, "X a": 4, "WX a": 4, "F a": 2, "G a": 2,
             "a U b": 3, "G(a -> X b)": 3, "G F a": 2, "Y a": 1, "O a": 3,
             "G(press(OFF_BUTTON) -> load == OFF)": 2}
    for text, n in sizes.items():
        assert compile_dfa(text).num_states == n, text


def test_earliest_violation_examples() -> None:
    d = compile_dfa("G(press(OFF_BUTTON) -> load == OFF)")
    ok, off, press = frozenset(), frozenset({"load == OFF"}), frozenset({"press(OFF_BUTTON)"})
    assert d.earliest_violation([ok, off | press, ok]) is None
    assert d.earliest_violation([ok, press, ok, ok]) == 1
    e = compile_dfa("F led_off")
    assert e.earliest_violation([ok, ok, ok]) == 2          # unmet eventuality: last index
    assert e.earliest_violation([ok, frozenset({"led_off"})]) is None
    x = compile_dfa("X false")
    assert x.earliest_violation([ok]) == 0


def test_empty_trace_is_rejected_as_input() -> None:
    d = compile_dfa("a")
    for call in (d.accepts, d.earliest_violation, d.run):
        with pytest.raises(ValueError):
            call([])
    with pytest.raises(ValueError):
        ProductRunner([d]).run([])


def test_compile_is_cached_and_ignores_spans() -> None:
    f1 = parse_formula("G(a -> F b)")
    f2 = parse_formula("  G(a ->  F b)", line=4, column=9)
    assert compile_dfa(f1) is compile_dfa(f2) is compile_dfa("G(a -> F b)")


def test_translation_speed_of_four_invariants() -> None:
    import time

    f = parse_formula(" & ".join(f"G(sp{i} -> X sq{i})" for i in range(4)))
    t = time.perf_counter()
    d = compile_dfa(f)
    assert time.perf_counter() - t < 0.1
    assert d.num_states == 17


def test_atoms_outside_the_dfa_are_ignored() -> None:
    d = compile_dfa("G !a")
    assert d.atoms == {"a"}
    assert d.accepts([frozenset({"b", "c"}), frozenset({"zzz"})])
    assert not d.accepts([frozenset({"a", "b"})])
    t = compile_dfa("a | !a")
    assert t.atoms == frozenset() and t.num_states == 1


@given(formulas(max_depth=3), st.sampled_from(ATOMS))
def test_unused_atoms_do_not_change_the_dfa(f: Formula, extra: str) -> None:
    g = And(f, Or(Atom(extra), Not(Atom(extra))))
    assert compile_dfa(f).structure() == compile_dfa(g).structure()


def test_formulas_with_many_atoms_get_a_larger_workspace() -> None:
    names = [f"m{i}" for i in range(70)]
    f = parse_formula("G(" + " | ".join(names) + ")")
    d = compile_dfa(f)
    assert d.atoms == set(names) and d.num_states == 2
    assert d.accepts([frozenset({"m69"}), frozenset({"m0"})])
    assert not d.accepts([frozenset({"m69"}), frozenset()])
    assert compile_dfa("G(a -> X b)").num_states == 3  # and small ones still work after
