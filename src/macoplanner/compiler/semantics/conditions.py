"""State conditions: the one semantics of every condition the checker evaluates.

Preconditions, effect guards (`when`), auto-transition triggers, safety triggers, mode
predicates, LED logic, FSM guards, `verify` steps and the state atoms of LTLf rules are all
lowered once, by `lowering.Lowerer`, from the IR's expression trees into the small resolved
trees (`LCond`) defined here. Every evaluator of a lowered tree comes from one definition (the comparison
table `CMP` and the Kleene connectives `CONNECTIVES`), in two logics that agree on fully known
states (property tests check it):

* `python_source` turns it into a two-valued Python expression over the state list `s` and
  the action context `A`, compiled once per device: the fast path of the rollout;
* `kleene_source` into the three-valued one, and `eval3` interprets it, in Kleene's logic,
  where `None` means "depends on an unknown value": used whenever Abs() left a value unknown,
  so that nothing that depends on an unknown value is ever silently true.

Lowered trees are tuples (hashable, picklable, cheap to store in the compiled cache):

    ("const", bool)                      ("truth", slot)        a boolean variable is true
    ("cmp", op, term, term)              ("pat", index)         the step's action matches
    ("not", c)   ("and", (c, ...))   ("or", (c, ...))           pattern `index`

and terms are ("slot", i, affine|None), ("const", v), ("arg", k, affine|None) with k = 1 for
`$value` and k = 2 for `$seconds`; an affine (scale, offset) converts a number to the unit of
the other side. The action context is `A = (pattern bits, $value, $seconds)`.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence
from typing import Any

from macoplanner.compiler.semantics.values import UNKNOWN

LCond = tuple[Any, ...]
Term = tuple[Any, ...]
TRUE: LCond = ("const", True)
FALSE: LCond = ("const", False)
NO_ACTION: tuple[int, Any, Any] = (0, None, None)
CondFn = Callable[[list[Any], tuple[Any, ...]], Any]


def __getattr__(name: str) -> Any:
    """`Lowerer` and `LowerError` live in `lowering` (compile time), loaded on first use, so
    that evaluating lowered trees never loads the type rules."""
    if name in ("Lowerer", "LowerError"):
        from macoplanner.compiler.semantics import lowering

        return getattr(lowering, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")



# ------------------------------------------------------------------ tree algebra


def negate(c: LCond) -> LCond:
    if c[0] == "const":
        return FALSE if c[1] else TRUE
    if c[0] == "not":
        return c[1]
    return ("not", c)


def conj(cs: list[LCond]) -> LCond:
    out: list[LCond] = []
    for c in cs:
        if c == FALSE:
            return FALSE
        if c == TRUE:
            continue
        out.extend(c[1] if c[0] == "and" else (c,))
    if not out:
        return TRUE
    return out[0] if len(out) == 1 else ("and", tuple(out))


def disj(cs: list[LCond]) -> LCond:
    out: list[LCond] = []
    for c in cs:
        if c == TRUE:
            return TRUE
        if c == FALSE:
            continue
        out.extend(c[1] if c[0] == "or" else (c,))
    if not out:
        return FALSE
    return out[0] if len(out) == 1 else ("or", tuple(out))


def deps(c: LCond | Term) -> frozenset[int]:
    """The slots a lowered condition or term reads."""
    out: set[int] = set()
    stack: list[Any] = [c]
    while stack:
        n = stack.pop()
        tag = n[0]
        if tag in ("slot", "truth"):
            out.add(n[1])
        elif tag == "cmp":
            stack.extend((n[2], n[3]))
        elif tag == "not":
            stack.append(n[1])
        elif tag in ("and", "or"):
            stack.extend(n[1])
    return frozenset(out)


def pattern_refs(c: LCond) -> frozenset[int]:
    """The pattern indices a lowered condition tests."""
    out: set[int] = set()
    stack: list[Any] = [c]
    while stack:
        n = stack.pop()
        if n[0] == "pat":
            out.add(n[1])
        elif n[0] == "not":
            stack.append(n[1])
        elif n[0] in ("and", "or"):
            stack.extend(n[1])
    return frozenset(out)


# ------------------------------------------------------------------ the logic, once
# Every evaluator of lowered trees is produced from these two tables: the comparison
# operators (their Python symbol and function) and the connectives of Kleene's strong
# three-valued logic (None = unknown), each with the Python keyword that is its restriction to
# known values. `eval3` interprets a tree with them; `python_source` generates two-valued code
# with the keywords, `kleene_source` three-valued code that calls the same functions.

CMP: dict[str, Callable[[Any, Any], bool]] = {
    "==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
    ">": operator.gt, ">=": operator.ge,
}
#: the mirror of each comparison: `a op b` is `b FLIP[op] a`
FLIP = {"==": "==", "!=": "!=", "<": ">", "<=": ">=", ">": "<", ">=": "<="}
ORDERING = frozenset({"<", "<=", ">", ">="})


def not3(v: bool | None) -> bool | None:
    return None if v is None else not v


def and3(*vs: bool | None) -> bool | None:
    """False if any conjunct is false, else unknown if any is unknown."""
    if False in vs:
        return False
    return None if None in vs else True


def or3(*vs: bool | None) -> bool | None:
    """True if any disjunct is true, else unknown if any is unknown."""
    if True in vs:
        return True
    return None if None in vs else False


#: connective → (its Kleene function, the Python keyword of its two-valued restriction)
CONNECTIVES: dict[str, tuple[Callable[..., bool | None], str]] = {
    "not": (not3, "not"), "and": (and3, "and"), "or": (or3, "or"),
}
_NAMESPACE: dict[str, Any] = {"__builtins__": {"float": float}, "U": UNKNOWN,
                              **{f"{tag}3": fn for tag, (fn, _) in CONNECTIVES.items()}}


# ------------------------------------------------------------------ generated code


def _const_src(v: Any) -> str:
    if isinstance(v, float) and math.isinf(v):
        return "float('inf')" if v > 0 else "-float('inf')"
    return repr(v)


def _read(t: Term) -> str | None:
    """The state or action value a term reads (None for a constant)."""
    if t[0] == "const":
        return None
    return f"s[{t[1]}]" if t[0] == "slot" else f"A[{t[1]}]"


def term_source(t: Term) -> str:
    base = _read(t)
    if base is None:
        return _const_src(t[1])
    aff = t[2]
    if aff is None or aff == (1.0, 0.0):
        return base
    scale, offset = aff
    if offset == 0.0:
        return f"({base} * {_const_src(scale)})"
    return f"({base} * {_const_src(scale)} + {_const_src(offset)})"


def _source(c: LCond, three: bool) -> str:
    tag = c[0]
    if tag == "const":
        return "True" if c[1] else "False"
    if tag == "truth":
        known = f"(s[{c[1]}] is True)"
        return f"(None if s[{c[1]}] is U else {known})" if three else known
    if tag == "pat":
        return f"((A[0] & {1 << c[1]}) != 0)"
    if tag == "cmp":
        known = f"({term_source(c[2])} {c[1]} {term_source(c[3])})"
        reads = [r for r in (_read(c[2]), _read(c[3])) if r is not None]
        if three and reads:
            return f"(None if {' or '.join(f'{r} is U' for r in reads)} else {known})"
        return known
    fn, keyword = CONNECTIVES[tag]
    args = [_source(x, three) for x in ((c[1],) if tag == "not" else c[1])]
    if three:
        return f"{tag}3({', '.join(args)})"
    if tag == "not":
        return f"(not {args[0]})"
    return "(" + f" {keyword} ".join(args) + ")"


def python_source(c: LCond) -> str:
    """A Python expression over `s` (state list) and `A` (action context) that is True or
    False exactly where `eval3` is, on states without unknown values."""
    return _source(c, False)


def kleene_source(c: LCond) -> str:
    """`python_source` in three-valued logic: None where the value depends on an unknown."""
    return _source(c, True)


def kleene_term_source(t: Term) -> str:
    r = _read(t)
    return term_source(t) if r is None else f"(U if {r} is U else {term_source(t)})"


def function_sources(conds: Sequence[LCond], terms: Sequence[Term], three: bool) -> list[str]:
    """`def c{i}(s, A)` for each condition and `def v{i}(s, A)` for each effect value."""
    tsrc = kleene_term_source if three else term_source
    return ([f"def c{i}(s, A):\n    return {_source(c, three)}" for i, c in enumerate(conds)]
            + [f"def v{i}(s, A):\n    return {tsrc(t)}" for i, t in enumerate(terms)])


def compile_function(c: LCond, three: bool = False) -> CondFn:
    """One lowered condition as a Python function (two- or three-valued)."""
    return compile_functions([c], [], three)[0][0]


def compile_functions(conds: Sequence[LCond], terms: Sequence[Term], three: bool
                      ) -> tuple[list[CondFn], list[CondFn]]:
    """Conditions and effect values as Python functions, generated as one module (one
    `compile` for a whole device): two-valued, or three-valued where UNKNOWN propagates."""
    ns = dict(_NAMESPACE)
    source = "\n".join(function_sources(conds, terms, three)) + "\n"
    exec(compile(source, "<conditions>", "exec"), ns)
    return ([ns[f"c{i}"] for i in range(len(conds))],
            [ns[f"v{i}"] for i in range(len(terms))])


# ------------------------------------------------------------------ the interpreter


def term3(t: Term, s: list[Any], A: tuple[Any, ...]) -> Any:
    tag = t[0]
    if tag == "const":
        return t[1]
    v = s[t[1]] if tag == "slot" else A[t[1]]
    if v is UNKNOWN:
        return UNKNOWN
    aff = t[2]
    if aff is None:
        return v
    return aff[0] * v + aff[1]


def eval3(c: LCond, s: list[Any], A: tuple[Any, ...] = NO_ACTION) -> bool | None:
    """Kleene's strong three-valued logic: None = depends on an unknown value. The
    interpreter for conditions met once (goals, verify steps, explorations): the connectives
    short-circuit as their functions in `CONNECTIVES` define."""
    tag = c[0]
    if tag == "const":
        return c[1]
    if tag == "truth":
        v = s[c[1]]
        return None if v is UNKNOWN else v is True
    if tag == "pat":
        return (A[0] >> c[1]) & 1 == 1
    if tag == "cmp":
        left, right = term3(c[2], s, A), term3(c[3], s, A)
        if left is UNKNOWN or right is UNKNOWN:
            return None
        return CMP[c[1]](left, right)
    if tag == "not":
        return not3(eval3(c[1], s, A))
    stop = tag == "or"  # the value that decides the connective on its own
    result: bool | None = not stop
    for x in c[1]:
        v = eval3(x, s, A)
        if v is stop:
            return stop
        if v is None:
            result = None
    return result
