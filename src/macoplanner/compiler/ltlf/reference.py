"""Reference semantics of LTLf with past: a direct transcription of the definitions.

This is the oracle that tests and the `fuzz` verb compare the automata against, so it is
deliberately naive (exponential in nesting, no automata, no shared code with `dfa.py` except the
AST). Finite-trace semantics of De Giacomo & Vardi (2013) on non-empty traces:
positions are 0..n-1; `X` needs a next position, `WX` holds at the last one; `Y` needs a
previous position.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

from macoplanner.ir_schema import ltlf as ast
from macoplanner.ir_schema.ltlf import Formula

Trace = Sequence[Collection[str]]


def holds(f: Formula, trace: Trace, i: int = 0) -> bool:
    """Whether `f` holds at position `i` of the non-empty `trace` (sets of true atom texts)."""
    if not trace:
        raise ValueError("LTLf traces are non-empty")
    if not 0 <= i < len(trace):
        raise ValueError(f"position {i} outside a trace of length {len(trace)}")
    return _Evaluator(trace).holds(f, i)


class _Evaluator:
    """Memoises (subformula, position) so nested temporal operators stay polynomial; the
    memo only caches, each case below is the textbook definition."""

    def __init__(self, trace: Trace) -> None:
        self.t = trace
        self.memo: dict[tuple[Formula, int], bool] = {}

    def holds(self, f: Formula, i: int) -> bool:
        key = (f, i)
        v = self.memo.get(key)
        if v is None:
            v = self.memo[key] = self._eval(f, i)
        return v

    def _eval(self, f: Formula, i: int) -> bool:
        t, n, h = self.t, len(self.t), self.holds
        match f:
            case ast.Top():
                return True
            case ast.Bottom():
                return False
            case ast.Atom(text=text):
                return text in t[i]
            case ast.Not(a=a):
                return not h(a, i)
            case ast.And(a=a, b=b):
                return h(a, i) and h(b, i)
            case ast.Or(a=a, b=b):
                return h(a, i) or h(b, i)
            case ast.Implies(a=a, b=b):
                return (not h(a, i)) or h(b, i)
            case ast.Iff(a=a, b=b):
                return h(a, i) == h(b, i)
            case ast.Next(a=a):
                return i + 1 < n and h(a, i + 1)
            case ast.WeakNext(a=a):
                return i + 1 >= n or h(a, i + 1)
            case ast.Eventually(a=a):
                return any(h(a, j) for j in range(i, n))
            case ast.Always(a=a):
                return all(h(a, j) for j in range(i, n))
            case ast.Until(a=a, b=b):
                return any(h(b, k) and all(h(a, j) for j in range(i, k))
                           for k in range(i, n))
            case ast.Release(a=a, b=b):
                # b holds everywhere up to and including the first a (or at every position).
                return all(h(b, k) or any(h(a, j) for j in range(i, k))
                           for k in range(i, n))
            case ast.WeakUntil(a=a, b=b):
                return (any(h(b, k) and all(h(a, j) for j in range(i, k))
                            for k in range(i, n))
                        or all(h(a, j) for j in range(i, n)))
            case ast.Yesterday(a=a):
                return i > 0 and h(a, i - 1)
            case ast.Once(a=a):
                return any(h(a, j) for j in range(0, i + 1))
            case ast.Historically(a=a):
                return all(h(a, j) for j in range(0, i + 1))
            case ast.Since(a=a, b=b):
                return any(h(b, k) and all(h(a, j) for j in range(k + 1, i + 1))
                           for k in range(0, i + 1))
        raise TypeError(f"not an LTLf formula: {f!r}")


def accepts(f: Formula, trace: Trace) -> bool:
    """`f` holds at position 0."""
    return holds(f, trace, 0)
