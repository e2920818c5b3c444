"""Hypothesis strategies for the plans `macoplanner fuzz` and the tests feed both verifiers.

A plan is one of the device's seeds (`fuzz_gen.PlanSpace`: the empty plan first) put through
changes: each seed step is kept, dropped, given another value or written in another form;
each start-state entry is kept or dropped; then up to four edits (insert, append, drop,
duplicate or swap a step, change a step's value or form, set a start-state entry, truncate,
splice another seed's tail); now and then a mistake both verifiers must refuse as input.

Every choice is a hypothesis draw that shrinks towards less: a seed step's choice towards
dropping it, a start-state entry's towards leaving it out, the edit list towards none, an
index towards the first seed and the first vocabulary entry. So the shrinker, not hand-written
delta debugging, makes a failing plan small. Edit arguments are plain integers taken modulo the
size of what they index, so that they stay meaningful while other parts of the plan shrink.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from hypothesis import strategies as st

from macoplanner.checker.fuzz_gen import Plan, PlanSpace, Step

Draw = Callable[[st.SearchStrategy[Any]], Any]
Case = tuple[Plan, list[Step]]

#: A seed step's or start-state entry's draw: 0 drops it, 1..KEEP keep it, above that changes.
KEEP = 12
STEP_CHANGES = ("value", "form")
EDITS = ("insert", "insert", "append", "state", "state", "drop", "duplicate", "swap", "value",
         "form", "truncate", "splice")
#: One plan in INVALID_ONE_IN gets a deliberate input mistake.
INVALID_ONE_IN = 50

_U16 = st.integers(0, 2**16 - 1)
_EDIT_LISTS = st.lists(st.tuples(st.sampled_from(EDITS), _U16, _U16, _U16), max_size=4)
_TAILS = st.lists(_U16, min_size=1, max_size=3)
_INTS: dict[tuple[int, int], st.SearchStrategy[int]] = {}


def drawn_int(draw: Draw, lo: int, hi: int) -> int:
    """`draw(st.integers(lo, hi))` without building the strategy on every draw (shared with
    the tests' own spec strategies)."""
    strategy = _INTS.get((lo, hi))
    if strategy is None:
        strategy = _INTS[(lo, hi)] = st.integers(lo, hi)
    return draw(strategy)


def _at(seq: Sequence[Any], i: int) -> Any:
    return seq[i % len(seq)]


def _changed(space: PlanSpace, step: Step, how: str, i: int) -> Step:
    """`step` with another value of the same primitive on the same control (`value`), or
    the same value written another way (`form`); unchanged where there is none."""
    if how == "value":
        pool = space.alternatives.get((step["action"], step.get("target")), [])
    else:
        pool = space.forms(step)
    return dict(_at(pool, i)) if pool else step


def edit(space: PlanSpace, plan: Plan, kind: str, a: int, b: int, c: int) -> None:
    """Apply one edit to `plan` in place; `a`, `b`, `c` index modulo what they pick from."""
    steps: list[Step] = plan["steps"]
    n = len(steps)
    if kind == "state":
        if space.settings:
            names, values = _at(space.settings, a)
            plan["initial_state"][_at(names, b)] = _at(values, c)
    elif kind in ("insert", "append") or (not steps and kind != "splice"):
        at = n if kind == "append" else a % (n + 1)
        steps.insert(at, dict(_at(space.vocabulary, b)))
    elif kind == "drop":
        steps.pop(a % n)
    elif kind == "duplicate":
        steps.insert(a % n, dict(steps[a % n]))
    elif kind == "swap":
        i, j = a % n, b % n
        steps[i], steps[j] = steps[j], steps[i]
    elif kind in STEP_CHANGES:
        steps[a % n] = _changed(space, steps[a % n], kind, b)
    elif kind == "truncate":
        del steps[a % (n + 1):]
    else:  # splice: the tail of another seed from a cut
        other = _at(space.seeds, a)["steps"]
        steps[b % (n + 1):] = [dict(s) for s in other[c % (len(other) + 1):]]


def _invalid(space: PlanSpace, plan: Plan, a: int, b: int) -> None:
    """One mistake either verifier must refuse: a bad step inserted or a bad state entry."""
    if a % 2 and space.invalid_settings:
        name, value = _at(space.invalid_settings, b)
        plan["initial_state"][name] = value
    else:
        steps = plan["steps"]
        steps.insert(b % (len(steps) + 1), dict(_at(space.invalid_steps, a // 2)))


@st.composite
def plans(draw: Draw, space: PlanSpace) -> Plan:
    """A plan.json document for the device of `space` (see the module docstring)."""
    seed = _at(space.seeds, drawn_int(draw, 0, len(space.seeds) - 1))
    state = {k: v for k, v in seed["initial_state"].items() if drawn_int(draw, 0, KEEP)}
    steps: list[Step] = []
    for step in seed["steps"]:
        op = drawn_int(draw, 0, KEEP + len(STEP_CHANGES))
        if op == 0:
            continue
        steps.append(step if op <= KEEP else
                     _changed(space, step, STEP_CHANGES[op - KEEP - 1], draw(_U16)))
    plan = space.plan(state, steps)
    for kind, a, b, c in draw(_EDIT_LISTS):
        edit(space, plan, kind, a, b, c)
    if drawn_int(draw, 0, INVALID_ONE_IN - 1) == INVALID_ONE_IN - 1:
        _invalid(space, plan, draw(_U16), draw(_U16))
    return plan


def tails(space: PlanSpace) -> st.SearchStrategy[list[Step]]:
    """One to three vocabulary steps, to append to a plan (the extension check)."""
    return _TAILS.map(lambda ix: [dict(_at(space.vocabulary, i)) for i in ix])


def cases(space: PlanSpace) -> st.SearchStrategy[Case]:
    """(plan, tail): what one fuzz example checks."""
    return st.tuples(plans(space), tails(space))
