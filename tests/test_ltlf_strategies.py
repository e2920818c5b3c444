"""Hypothesis strategies for LTLf formulas and traces, shared by the test_ltlf_* modules.

Kept in a test module (with a sanity test of its own) so other test files can import it:
pytest puts this directory on sys.path.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest
from hypothesis import find, given, settings
from hypothesis import strategies as st

from macoplanner.ir_schema import ltlf as ast
from macoplanner.ir_schema.ltlf import Formula

ATOMS = ("a", "b", "c", "d")

FUTURE_UNARY = (ast.Next, ast.WeakNext, ast.Eventually, ast.Always)
PAST_UNARY = (ast.Yesterday, ast.Once, ast.Historically)
FUTURE_BINARY = (ast.Until, ast.Release, ast.WeakUntil)
PAST_BINARY = (ast.Since,)
BOOL_BINARY = (ast.And, ast.Or, ast.Implies, ast.Iff)


# Formulas are decoded from one drawn byte string, in prefix order: one byte per node picks its
# kind and operator. One choice per formula instead of two strategy draws per node makes
# generation about four times cheaper, which is what lets every LTLf property run the profile's
# full 10,000 examples in CI. The mapping is monotone (smaller byte = leaf, then unary, then
# binary), and a zero byte is no node at all, so the shrinker, which lowers and zeroes bytes,
# can both cut a subtree to a leaf and splice a node out: failures shrink as far as with
# per-node strategies (engine bugs planted on purpose shrank to `true W a`, `X(a S a)` and
# `X true`).
_LEAF, _UNARY = 72, 144       # byte < 72: leaf (28%), < 144: unary (28%), else binary (44%)
_ROOT_LEAF = 9                # the root is rarely a bare leaf (3.5%): those examples teach little
_SKIP = 0                     # no node: lets the shrinker remove a node, keeping what follows


def formulas(max_depth: int = 6, atoms: tuple[str, ...] = ATOMS, past: bool = True,
             future: bool = True, weak_until: bool = True,
             leaves: st.SearchStrategy[Formula] | None = None) -> st.SearchStrategy[Formula]:
    """Formulas of nesting depth <= max_depth over `atoms` (plus true/false), or over drawn
    `leaves` when given."""
    unary: tuple[type, ...] = (ast.Not,)
    binary: tuple[type, ...] = BOOL_BINARY
    if future:
        unary += FUTURE_UNARY
        binary += FUTURE_BINARY if weak_until else (ast.Until, ast.Release)
    if past:
        unary += PAST_UNARY
        binary += PAST_BINARY
    shape = st.binary(min_size=2 ** (max_depth + 1) - 1, max_size=2 ** (max_depth + 1) - 1)
    if leaves is None:
        table = [ast.Atom(a) for a in atoms] + [ast.Top(), ast.Bottom()]
        return shape.map(lambda data: _decode(data, max_depth, unary, binary,
                                              lambda b: table[b % len(table)]))
    drawn = leaves

    @st.composite
    def with_leaves(draw: st.DrawFn) -> Formula:
        return _decode(draw(shape), max_depth, unary, binary, lambda _b: draw(drawn))

    return with_leaves()


def _decode(data: bytes, max_depth: int, unary: tuple[type, ...], binary: tuple[type, ...],
            leaf: Callable[[int], Formula]) -> Formula:
    pos = 0

    def node(depth: int) -> Formula:
        nonlocal pos
        while pos < len(data) and data[pos] == _SKIP:  # a zeroed byte splices its node out
            pos += 1
        if pos == len(data):
            return leaf(0)
        b = data[pos]
        pos += 1
        if depth == 0 or b < (_ROOT_LEAF if depth == max_depth else _LEAF):
            return leaf(b - 1)  # byte 1 is the first atom
        if b < _UNARY:
            return unary[b % len(unary)](node(depth - 1))
        op = binary[b % len(binary)]
        left = node(depth - 1)
        return op(left, node(depth - 1))

    return node(max_depth)


def letters(atoms: tuple[str, ...] = ATOMS) -> st.SearchStrategy[frozenset[str]]:
    """Subsets of `atoms`, drawn as one bit mask (much cheaper than a set strategy)."""
    subsets = _subsets(atoms)
    return st.integers(0, len(subsets) - 1).map(subsets.__getitem__)


def _subsets(atoms: tuple[str, ...]) -> list[frozenset[str]]:
    return [frozenset(a for i, a in enumerate(atoms) if m >> i & 1)
            for m in range(1 << len(atoms))]


def traces(atoms: tuple[str, ...] = ATOMS, min_size: int = 1,
           max_size: int = 12) -> st.SearchStrategy[list[frozenset[str]]]:
    """Traces drawn as one byte string, a letter per byte (its low bits are the atom mask)."""
    subsets = _subsets(atoms)
    return st.binary(min_size=min_size, max_size=max_size).map(
        lambda data: [subsets[b % len(subsets)] for b in data])


# Atoms with the richer shapes of the concrete syntax, in canonical text, for parser round
# trips. Identifiers include near-keywords (`Xa`, `WXb`, `true_`) that must stay atoms.
_IDENT = st.sampled_from(("a", "b", "p1", "OFF_BUTTON", "load", "temp_c", "_x", "Xa",
                          "WXb", "Fy", "GO", "Us", "true_", "falsey", "S1", "H2O", "degC"))
_NUMBER = st.sampled_from(("0", "5", "20", "-2.5", "300", "1.5", "-7"))
_QUANTITY = st.one_of(_NUMBER, st.builds(lambda n, u: f"{n} {u}", _NUMBER, _IDENT))
_TARGET = st.one_of(_IDENT, st.just("*"), _IDENT.map(lambda k: f"any {k}"))
_VALUE = st.one_of(_IDENT, _QUANTITY, st.just("*"))
_CALL = st.one_of(st.just("wait"), st.builds(
    lambda prim, target, value: f"{prim}({target}{', ' + value if value else ''})",
    st.sampled_from(("move_to", "press", "toggle", "rotate")), _TARGET, st.none() | _VALUE))
_OPERAND = st.one_of(_IDENT, _QUANTITY, st.sampled_from(("true", "false")))
_COMPARISON = st.builds(lambda a, op, b: f"{a} {op} {b}", _OPERAND,
                        st.sampled_from(("==", "!=", "<", "<=", ">", ">=")), _OPERAND)
atom_texts = st.one_of(_IDENT, _CALL, _COMPARISON)
rich_leaves = st.one_of(atom_texts.map(ast.Atom), st.sampled_from((ast.Top(), ast.Bottom())))


@given(formulas(), traces())
@settings(max_examples=200)  # a sanity check of the generators, not a property of the engine
def test_strategies_generate_formulas_and_nonempty_traces(f: Formula, t: list) -> None:
    assert isinstance(f, Formula)
    assert ast.depth(f) <= 6
    assert 1 <= len(t) <= 12
    assert ast.atoms(f) <= set(ATOMS)


@pytest.mark.parametrize("op", (ast.Not, *FUTURE_UNARY, *PAST_UNARY, *BOOL_BINARY, *FUTURE_BINARY,
                                *PAST_BINARY, ast.Top, ast.Bottom), ids=lambda op: op.__name__)
def test_every_operator_is_generated(op: type) -> None:
    find(formulas(), lambda f: any(isinstance(g, op) for g in ast.subformulas(f)))


def test_full_depth_is_generated_and_zero_bytes_shrink_to_the_first_atom() -> None:
    find(formulas(), lambda f: ast.depth(f) == 6)
    assert find(formulas(), lambda f: True) == ast.Atom("a")
    assert find(traces(), lambda t: True) == [frozenset()]
