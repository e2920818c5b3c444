"""The evaluators of lowered conditions are one logic (hypothesis, on random lowered trees).

* the connectives' Kleene functions restrict to Python's keywords on known values;
* generated two-valued code, generated three-valued code and the interpreter `eval3` agree
  wherever every value is known, and the generated three-valued code agrees with `eval3`
  everywhere;
* Kleene is sound: a decided result holds for every completion of the unknown values;
* and exact on read-once trees (each unknown variable read by one comparison): there an
  undecided result has two completions that decide it differently.
"""

from __future__ import annotations

import itertools
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.values import UNKNOWN
from strategies import examples

# slots: 0, 1 enums over {P, Q, R}; 2, 3 booleans; 4, 5 numbers. A = (pattern bits, $value,
# $seconds) with numeric arguments.
ENUMS, BOOLS, NUMBERS = (0, 1), (2, 3), (4, 5)
LETTERS = ("P", "Q", "R")
CONSTS = (-1.0, 0.0, 1.5, 3.0)
AFFINES = ((1.0, 0.0), (2.0, 1.0), (-1.0, 0.5))
OPS = tuple(C.CMP)
GRID = (-1e6, 1e6, *(k / 4 for k in range(-40, 41)))

ops = st.sampled_from(OPS)
eq_ops = st.sampled_from(("==", "!="))
number_term = st.builds(lambda i, a: ("slot", i, a), st.sampled_from(NUMBERS),
                        st.sampled_from(AFFINES))
arg_term = st.builds(lambda k, a: ("arg", k, a), st.sampled_from((1, 2)),
                     st.sampled_from(AFFINES))
const_term = st.sampled_from(CONSTS).map(lambda c: ("const", c))
leaves = st.one_of(
    st.booleans().map(lambda b: ("const", b)),
    st.sampled_from(BOOLS).map(lambda i: ("truth", i)),
    st.sampled_from((0, 1)).map(lambda k: ("pat", k)),
    st.builds(lambda op, i, v: ("cmp", op, ("slot", i, None), ("const", v)), eq_ops,
              st.sampled_from(ENUMS), st.sampled_from(LETTERS)),
    st.builds(lambda op: ("cmp", op, ("slot", 0, None), ("slot", 1, None)), eq_ops),
    st.builds(lambda op, a, b: ("cmp", op, a, b), ops, number_term | arg_term,
              const_term | number_term),
)
lowered = st.recursive(
    leaves,
    lambda inner: st.one_of(
        inner.map(lambda c: ("not", c)),
        st.tuples(st.sampled_from(("and", "or")), st.lists(inner, min_size=2, max_size=3)
                  ).map(lambda t: (t[0], tuple(t[1])))),
    max_leaves=8)


def slot_values(i: int) -> tuple[Any, ...]:
    if i in ENUMS:
        return LETTERS
    if i in BOOLS:
        return (False, True)
    return CONSTS


states = st.tuples(*(st.sampled_from(slot_values(i)) for i in range(6))).map(list)
actions = st.tuples(st.integers(0, 3), st.sampled_from(CONSTS), st.sampled_from(CONSTS))


@st.composite
def partial_states(draw: Any) -> list[Any]:
    s = draw(states)
    unknown = draw(st.sets(st.integers(0, 5)))
    return [UNKNOWN if i in unknown else v for i, v in enumerate(s)]


def evaluators(c: C.LCond) -> tuple[C.CondFn, C.CondFn]:
    return C.compile_function(c), C.compile_function(c, three=True)


def leaves_of(c: C.LCond) -> list[C.LCond]:
    if c[0] == "not":
        return leaves_of(c[1])
    if c[0] in ("and", "or"):
        return [x for y in c[1] for x in leaves_of(y)]
    return [c]


def test_kleene_connectives_restrict_to_the_python_keywords() -> None:
    for tag, (fn, keyword) in C.CONNECTIVES.items():
        for args in itertools.product((False, True), repeat=1 if tag == "not" else 2):
            expected = eval(f"{keyword} {args[0]}" if tag == "not"
                            else f"{args[0]} {keyword} {args[1]}")
            assert fn(*args) is expected


# Each example generates and compiles Python for its condition (~7 ms): a fixed share of the
# profile, like the other properties that build code or specs per example.
PER_CONDITION = settings(max_examples=examples(2_000), deadline=None)


@PER_CONDITION
@given(lowered, states, actions)
def test_generated_code_and_interpreter_agree_on_known_states(
        c: C.LCond, s: list[Any], A: tuple[Any, ...]) -> None:
    two, three = evaluators(c)
    v = C.eval3(c, s, A)
    assert isinstance(v, bool)
    assert two(s, A) is v
    assert three(s, A) is v


@PER_CONDITION
@given(lowered, partial_states(), actions)
def test_kleene_is_sound_and_generated_three_valued_code_agrees(
        c: C.LCond, s: list[Any], A: tuple[Any, ...]) -> None:
    v = C.eval3(c, s, A)
    assert C.compile_function(c, three=True)(s, A) is v
    unknown = [i for i, x in enumerate(s) if x is UNKNOWN]
    outcomes = {C.eval3(c, full, A) for full in _completions(c, s, A)}
    if v is not None:
        assert outcomes == {v}  # sound: every completion agrees with the decided value
    elif _read_once(c, unknown):
        assert outcomes == {False, True}  # exact: the unknown values do decide it


def _reads(c: C.LCond) -> list[int]:
    if c[0] == "truth":
        return [c[1]]
    if c[0] == "cmp":
        return [t[1] for t in (c[2], c[3]) if t[0] == "slot"]
    return []


def _read_once(c: C.LCond, unknown: list[int]) -> bool:
    reads = [i for leaf in leaves_of(c) for i in _reads(leaf)]
    return all(reads.count(i) <= 1 for i in unknown)


def _completions(c: C.LCond, s: list[Any], A: tuple[Any, ...]) -> list[list[Any]]:
    """States without unknowns: for each comparison or truth test reading an unknown value,
    one assignment of its unknowns that makes it true and one that makes it false (where
    such exist), combined in every way; unknowns nothing reads take their first value."""
    options: list[list[dict[int, Any]]] = []
    for leaf in leaves_of(c):
        free = sorted({i for i in _reads(leaf) if s[i] is UNKNOWN})
        if not free:
            continue
        found: dict[bool | None, dict[int, Any]] = {}
        for combo in itertools.product(*(GRID if i in NUMBERS else slot_values(i)
                                         for i in free)):
            t = list(s)
            for i, x in zip(free, combo, strict=True):
                t[i] = x
            found.setdefault(C.eval3(leaf, t, A), dict(zip(free, combo, strict=True)))
            if len(found) == 2:
                break
        options.append(list(found.values()))
    out = []
    for choice in itertools.product(*options):
        full = [slot_values(i)[0] if v is UNKNOWN else v for i, v in enumerate(s)]
        for assignment in choice:
            for i, x in assignment.items():
                full[i] = x
        out.append(full)
    return out
