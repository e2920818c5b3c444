"""Hypothesis strategies for LTLf formulas and traces, shared by the test_ltlf_* modules.

Kept in a test module (with a sanity test of its own) so other test files can import it:
pytest puts this directory on sys.path.
"""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from macoplanner.compiler.ltlf import ast
from macoplanner.compiler.ltlf.ast import Formula

ATOMS = ("a", "b", "c", "d")

FUTURE_UNARY = (ast.Next, ast.WeakNext, ast.Eventually, ast.Always)
PAST_UNARY = (ast.Yesterday, ast.Once, ast.Historically)
FUTURE_BINARY = (ast.Until, ast.Release, ast.WeakUntil)
PAST_BINARY = (ast.Since,)
BOOL_BINARY = (ast.And, ast.Or, ast.Implies, ast.Iff)


def formulas(max_depth: int = 6, atoms: tuple[str, ...] = ATOMS, past: bool = True,
             future: bool = True, weak_until: bool = True,
             leaves: st.SearchStrategy[Formula] | None = None) -> st.SearchStrategy[Formula]:
    """Formulas of nesting depth <= max_depth over `atoms` (plus true/false)."""
    unary: tuple[type, ...] = (ast.Not,)
    binary: tuple[type, ...] = BOOL_BINARY
    if future:
        unary += FUTURE_UNARY
        binary += FUTURE_BINARY if weak_until else (ast.Until, ast.Release)
    if past:
        unary += PAST_UNARY
        binary += PAST_BINARY
    if leaves is None:
        leaves = st.one_of(st.sampled_from(atoms).map(ast.Atom),
                           st.sampled_from((ast.Top(), ast.Bottom())))
    level = leaves
    for _ in range(max_depth):
        sub = level
        level = st.one_of(
            leaves,
            st.builds(lambda op, a: op(a), st.sampled_from(unary), sub),
            st.builds(lambda op, a, b: op(a, b), st.sampled_from(binary), sub, sub),
        )
    return level


def letters(atoms: tuple[str, ...] = ATOMS) -> st.SearchStrategy[frozenset[str]]:
    """Subsets of `atoms`, drawn as one bit mask (much cheaper than a set strategy)."""
    subsets = [frozenset(a for i, a in enumerate(atoms) if m >> i & 1)
               for m in range(1 << len(atoms))]
    return st.integers(0, len(subsets) - 1).map(subsets.__getitem__)


def traces(atoms: tuple[str, ...] = ATOMS, min_size: int = 1,
           max_size: int = 12) -> st.SearchStrategy[list[frozenset[str]]]:
    return st.lists(letters(atoms), min_size=min_size, max_size=max_size)


# Atoms with the richer shapes of the concrete syntax, for parser round trips.
# Identifiers include near-keywords (`Xa`, `WXb`, `true_`) that must stay atoms.
_IDENT = st.sampled_from(("a", "b", "p1", "press", "OFF_BUTTON", "load", "temp_c", "_x", "Xa",
                          "WXb", "Fy", "GO", "Us", "true_", "falsey", "S1", "H2O", "degC"))
_NUMBER = st.sampled_from(("0", "5", "20", "-2.5", "300", "1.50", "1e3", "-7"))
_QUANTITY = st.one_of(_NUMBER, st.builds(lambda n, u: f"{n} {u}", _NUMBER, _IDENT))
_ARG = st.one_of(_IDENT, _QUANTITY, st.just("*"))
_CALL = st.builds(lambda n, args: f"{n}({', '.join(args)})", _IDENT,
                  st.lists(_ARG, min_size=1, max_size=3))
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
