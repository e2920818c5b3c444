"""The DFA path against the reference evaluator, and the DFA's own contract.

Random formulas mix future and past operators (depth <= 6, <= 4 atoms); traces have 1..12
positions. Every property compares against `reference.holds`, which shares no code with the
automata.
"""

from __future__ import annotations

import itertools
from collections import deque

import pytest
from hypothesis import given
from hypothesis import strategies as st

from macoplanner.compiler.ltlf.dfa import (
    DFA,
    compile_dfa,
    distinguishing_trace,
    equivalent,
    includes,
    inclusion_counterexample,
)
from macoplanner.compiler.ltlf.product import ProductRunner, product
from macoplanner.compiler.ltlf.reference import holds
from macoplanner.grammar.ltlf import parse_formula
from macoplanner.ir_schema import ltlf as ast
from macoplanner.ir_schema.ltlf import (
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
from test_ltlf_strategies import ATOMS, formulas, traces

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

# Every property runs the profile's example count (10,000 under "ci").


@given(formulas(), st.lists(traces(), min_size=1, max_size=3), st.sampled_from(ATOMS))
def test_dfa_against_reference(f: Formula, ts: list[list[frozenset[str]]], extra: str) -> None:
    """Acceptance, earliest violation, stepping paths, dead states, witness, universality."""
    d = compile_dfa(f)
    fast = d.compiled_step()
    for t in ts:
        expected = holds(f, t)
        assert d.accepts(t) == expected
        ev = d.earliest_violation(t)
        assert (ev is None) == expected
        assert ev == _brute_earliest(d, t, expected)
        s1 = s2 = s3 = d.initial
        for letter in t:
            s1 = d.step(s1, letter)
            s2 = fast(s2, letter)
            s3 = d.step(s3, set(letter) | {"zz_not_an_atom"})  # unhashable; extra atom ignored
            assert s1 == s2 == s3
        assert d.run(t)[-1] == s1
    # dead = no accepting continuation; minimal and complete: <= 1 dead state, all reachable
    for s in range(d.num_states):
        assert d.is_dead(s) == _forward_doomed(d, s)
    assert sum(d.is_dead(s) for s in range(d.num_states)) <= 1
    reach, q = {d.initial}, deque([d.initial])
    while q:
        for y in d.successors(q.popleft()):
            if y not in reach:
                reach.add(y)
                q.append(y)
    assert reach == set(range(d.num_states))
    assert d.atoms <= ast.atoms(f)
    w = d.shortest_witness()
    assert (w is None) == d.is_empty()
    if w is not None:
        assert len(w) >= 1 and d.accepts(w) and holds(f, w)
    assert d.is_universal() == compile_dfa(Not(f)).is_empty()
    # an atom that does not matter changes nothing
    assert compile_dfa(And(f, Or(Atom(extra), Not(Atom(extra))))).structure() == d.structure()


SMALL = ("a", "b")
_SMALL_LETTERS = [frozenset(s) for r in range(3) for s in itertools.combinations(SMALL, r)]


def _extensions(max_len: int):
    for n in range(max_len + 1):
        yield from itertools.product(_SMALL_LETTERS, repeat=n)


@given(formulas(max_depth=4, atoms=SMALL), traces(SMALL, max_size=4))
def test_doomed_prefixes_and_shortest_witness_by_enumeration(f: Formula, t: list) -> None:
    """A prefix is doomed iff no extension is accepted: the reference decides extensions up
    to length 2, and the DFA's shortest accepting extension says when that is conclusive.
    The witness is checked to be shortest by enumerating all shorter traces."""
    d = compile_dfa(f)
    bound = 2
    s = d.initial
    for i, letter in enumerate(t):
        s = d.step(s, letter)
        prefix = t[: i + 1]
        ref_alive = any(holds(f, prefix + list(ext)) for ext in _extensions(bound))
        if d.is_dead(s):
            assert not ref_alive
        else:
            need = _shortest_extension(d, s)
            assert need is not None
            if need <= bound:
                assert ref_alive
    w = d.shortest_witness()
    if w is not None and len(w) <= 3:
        for n in range(1, len(w)):
            for u in itertools.product(_SMALL_LETTERS, repeat=n):
                assert not holds(f, list(u))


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
def test_guards_partition_the_letters(f: Formula) -> None:
    d = compile_dfa(f)
    for s in range(d.num_states):
        total = d.bdd.false
        for g in d.guards(s).values():
            assert g != d.bdd.false
            assert (total & g) == d.bdd.false  # disjoint
            total = total | g
            assert set(g.support) <= d.atoms
        assert total == d.bdd.true  # complete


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
    ("F expansion", lambda p, q: (Eventually(p), Or(p, Next(Eventually(p))))),
    ("G expansion", lambda p, q: (Always(p), And(p, WeakNext(Always(p))))),
    ("Y at the start", lambda p, q: (Yesterday(p), Bottom())),
    ("F last = true", lambda p, q: (Eventually(LAST), Top())),
    ("O at the start", lambda p, q: (Once(p), p)),
]


@given(p=phi, q=psi)
def test_known_equivalences_give_identical_minimal_dfas(p: Formula, q: Formula) -> None:
    """Each example checks every identity, so each one holds on the profile's full count of
    (p, q) pairs; drawing once for all 25 keeps that affordable."""
    for name, build in EQUIVALENCES:
        f, g = build(p, q)
        df, dg = compile_dfa(f), compile_dfa(g)
        assert df.num_states == dg.num_states, name
        assert df.structure() == dg.structure(), name
        assert equivalent(df, dg), name


@given(formulas(max_depth=4), formulas(max_depth=4), traces())
def test_pairs_equivalence_inclusion_products(f: Formula, g: Formula, t: list) -> None:
    df, dg = compile_dfa(f), compile_dfa(g)
    # equivalence: a distinguishing trace exists iff the canonical DFAs differ
    dist = distinguishing_trace(df, dg)
    assert (dist is None) == (df.structure() == dg.structure())
    if dist is not None:
        assert holds(f, dist) != holds(g, dist)
    # inclusion: a counterexample is in L(f) \ L(g); none means every trace agrees
    cex = inclusion_counterexample(df, dg)
    if cex is None:
        assert includes(dg, df) and dg.includes(df)
        assert not holds(f, t) or holds(g, t)
    else:
        assert len(cex) >= 1 and holds(f, cex) and not holds(g, cex)
        assert not includes(dg, df)
    # DFA(f & g) and DFA(f | g) are the minimized products, state for state
    conj, disj = compile_dfa(And(f, g)), compile_dfa(Or(f, g))
    assert conj.structure() == product([df, dg], "and").to_dfa().structure()
    assert disj.structure() == product([df, dg], "or").to_dfa().structure()
    assert df.includes(conj) and dg.includes(conj) and disj.includes(df)


@given(st.lists(formulas(max_depth=4), min_size=1, max_size=6),
       st.lists(traces(), min_size=1, max_size=3))
def test_lazy_product_and_runner_agree_with_reference(fs: list[Formula], ts: list) -> None:
    dfas = [compile_dfa(f) for f in fs]
    conj = product(dfas, "and")
    disj = product(dfas, "or")
    whole = compile_dfa(_conj(fs))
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
        # exact deadness of the product: doomed iff the conjunction is doomed there
        assert conj.earliest_violation(t) == whole.earliest_violation(t)
    w = conj.shortest_witness()
    assert (w is None) == whole.is_empty()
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


def test_four_invariants_give_seventeen_states() -> None:
    """Their translation time (target < 0.1 s) is checked by benchmarks/ltlf_bench.py."""
    f = parse_formula(" & ".join(f"G(sp{i} -> X sq{i})" for i in range(4)))
    assert compile_dfa(f).num_states == 17


def test_atoms_outside_the_dfa_are_ignored() -> None:
    d = compile_dfa("G !a")
    assert d.atoms == {"a"}
    assert d.accepts([frozenset({"b", "c"}), frozenset({"zzz"})])
    assert not d.accepts([frozenset({"a", "b"})])
    t = compile_dfa("a | !a")
    assert t.atoms == frozenset() and t.num_states == 1


def test_formulas_with_many_atoms_get_a_larger_workspace() -> None:
    names = [f"m{i}" for i in range(70)]
    f = parse_formula("G(" + " | ".join(names) + ")")
    d = compile_dfa(f)
    assert d.atoms == set(names) and d.num_states == 2
    assert d.accepts([frozenset({"m69"}), frozenset({"m0"})])
    assert not d.accepts([frozenset({"m69"}), frozenset()])
    assert compile_dfa("G(a -> X b)").num_states == 3  # and small ones still work after
