"""The reference verifier's LTLf rules on hand-checked traces (the property against the DFA
is in test_fuzz_properties.py)."""

from __future__ import annotations

import pytest

from macoplanner.checker.reference import LtlRule, Unsupported
from macoplanner.grammar.ltlf import parse_formula

E: frozenset[str] = frozenset()
A, B = frozenset({"a"}), frozenset({"b"})


def _violation(text: str, trace: list[frozenset[str]], complete: bool = True
               ) -> tuple[int, bool] | None:
    return LtlRule(parse_formula(text)).violation(trace, complete)


def test_a_safety_rule_is_doomed_where_it_first_fails() -> None:
    assert _violation("G a", [A, E, A]) == (1, True)
    assert _violation("G a", [A, E, A], complete=False) == (1, True)
    assert _violation("G a", [A, A]) is None


def test_an_open_eventuality_is_a_violation_only_at_the_end_of_a_complete_trace() -> None:
    assert _violation("G(a -> F b)", [E, A, E]) == (2, False)
    assert _violation("G(a -> F b)", [E, A, E], complete=False) is None
    assert _violation("G(a -> F b)", [A, B]) is None


def test_strong_next_at_the_end_and_until_broken_early() -> None:
    assert _violation("X a", [E]) == (0, False)  # one more position would do
    assert _violation("X false", [E]) == (0, True)
    assert _violation("a U b", [A, E, B]) == (1, True)


def test_past_operators_read_the_prefix() -> None:
    assert _violation("G(b -> Y a)", [A, B, B]) == (2, True)
    assert _violation("G(b -> O a)", [E, A, E, B]) is None
    assert _violation("G(b -> H a)", [A, E, B]) == (2, True)
    assert _violation("G(b -> (a S b))", [B, A, B]) is None


def test_a_past_operator_over_a_future_one_is_refused() -> None:
    with pytest.raises(Unsupported):
        LtlRule(parse_formula("G(O(F a))"))
