"""Hypothesis strategies for the plans `macoplanner fuzz` and the tests feed both verifiers.

A plan is one of the device's seeds (`fuzz_gen.PlanSpace`: the empty plan first) put through
changes: each seed step is kept, dropped, given another value or written in another form;
each start-state entry is kept or dropped; then up to four edits (insert, append, drop,
duplicate or swap a step, change a step's value or form, set a start-state entry, truncate,
splice another seed's tail); then up to three mutations aimed at the soundness classes
(`MUTATIONS`: positional steps rewritten as angles, emergency-only steps inserted, safety facts
flipped, set or left out, timers and waits put on the spec's thresholds); now and then a
mistake both verifiers must refuse as input. A case carries the names of the mutations that
changed its plan, so that the report can say how many plans each produced.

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
Case = tuple[Plan, list[Step], tuple[str, ...]]  # plan, tail, mutations that changed it

#: A seed step's or start-state entry's draw: 0 drops it, 1..KEEP keep it, above that changes.
KEEP = 12
STEP_CHANGES = ("value", "form", "angle")
EDITS = ("insert", "insert", "append", "state", "state", "drop", "duplicate", "swap", "value",
         "form", "truncate", "splice")
MUTATIONS = ("angle", "emergency", "fact", "timer")
#: One plan in INVALID_ONE_IN gets a deliberate input mistake.
INVALID_ONE_IN = 50

_U16 = st.integers(0, 2**16 - 1)
_EDIT_LISTS = st.lists(st.tuples(st.sampled_from(EDITS), _U16, _U16, _U16), max_size=4)
_MUTATION_LISTS = st.lists(st.tuples(st.sampled_from(MUTATIONS), _U16, _U16, _U16),
                           max_size=3)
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
    elif how == "angle":
        pool = space.angle_forms(step)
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


def mutate(space: PlanSpace, plan: Plan, kind: str, a: int, b: int, c: int) -> bool:
    """Apply one mutation of `MUTATIONS` to `plan` in place; whether it changed the plan.

    * angle: every step naming a position of a control with angles (`a` even), or one of them,
      rewritten as its angle form `b` (form 0, the detent angle itself, for every step alike);
      a plan without one gets one inserted;
    * emergency: an emergency-only step inserted at a position of the plan;
    * fact: a safety fact's start value flipped, set, or left out (unknown, if declared so);
    * timer: a time variable started at, or a wait put exactly at / just off a threshold."""
    before = repr(plan)
    steps: list[Step] = plan["steps"]
    state: dict[str, Any] = plan["initial_state"]
    if kind == "angle":
        at = [i for i, s in enumerate(steps) if space.angle_forms(s)]
        if not at and space.positional:  # none to rewrite: one inserted, as an angle
            steps.insert(a % (len(steps) + 1), dict(_at(space.positional, c)))
            at = [a % len(steps)]
        for i in at if a % 2 == 0 or not at else at[a // 2 % len(at):][:1]:
            steps[i] = dict(_at(space.angle_forms(steps[i]), b))
    elif kind == "emergency" and space.emergency:
        steps.insert(b % (len(steps) + 1), dict(_at(space.emergency, a)))
    elif kind == "fact" and space.facts:
        name, values = _at(space.facts, a)
        how = b % 3
        if how == 2:
            state.pop(name, None)
        elif how == 1 or state.get(name) not in values:
            state[name] = _at(values, c)
        else:  # flipped: the next value of its type (a boolean's other one)
            state[name] = values[(values.index(state[name]) + 1 + c % max(1, len(values) - 1))
                                 % len(values)]
    elif kind == "timer":
        waits = [i for i, s in enumerate(steps) if s["action"] == "wait"]
        how = b % 3
        if how == 0 and space.timer_values:
            var, value = _at(space.timer_values, c)
            state[var] = value
        elif space.boundary_waits:
            wait = {"action": "wait", "seconds": _at(space.boundary_waits, c)}
            if how == 2 and waits:
                steps[_at(waits, a)] = wait
            else:
                steps.insert(a % (len(steps) + 1), wait)
    return repr(plan) != before


def _invalid(space: PlanSpace, plan: Plan, a: int, b: int) -> None:
    """One mistake either verifier must refuse: a bad step inserted or a bad state entry."""
    if a % 2 and space.invalid_settings:
        name, value = _at(space.invalid_settings, b)
        plan["initial_state"][name] = value
    else:
        steps = plan["steps"]
        steps.insert(b % (len(steps) + 1), dict(_at(space.invalid_steps, a // 2)))


@st.composite
def tagged_plans(draw: Draw, space: PlanSpace) -> tuple[Plan, tuple[str, ...]]:
    """A plan.json document for the device of `space` (see the module docstring), with the
    mutations that changed it."""
    seed = _at(space.seeds, drawn_int(draw, 0, len(space.seeds) - 1))
    tags: dict[str, None] = {}
    state = {k: v for k, v in seed["initial_state"].items() if drawn_int(draw, 0, KEEP)}
    steps: list[Step] = []
    for step in seed["steps"]:
        op = drawn_int(draw, 0, KEEP + len(STEP_CHANGES))
        if op == 0:
            continue
        how = STEP_CHANGES[op - KEEP - 1] if op > KEEP else None
        new = step if how is None else _changed(space, step, how, draw(_U16))
        if how == "angle" and new != step:
            tags["angle"] = None
        steps.append(new)
    plan = space.plan(state, steps)
    for kind, a, b, c in draw(_EDIT_LISTS):
        edit(space, plan, kind, a, b, c)
    for kind, a, b, c in draw(_MUTATION_LISTS):
        if mutate(space, plan, kind, a, b, c):
            tags[kind] = None
    if drawn_int(draw, 0, INVALID_ONE_IN - 1) == INVALID_ONE_IN - 1:
        _invalid(space, plan, draw(_U16), draw(_U16))
    return plan, tuple(tags)


def plans(space: PlanSpace) -> st.SearchStrategy[Plan]:
    """The plans of `tagged_plans`, without their tags."""
    return tagged_plans(space).map(lambda t: t[0])


def tails(space: PlanSpace) -> st.SearchStrategy[list[Step]]:
    """One to three vocabulary steps, to append to a plan (the extension check)."""
    return _TAILS.map(lambda ix: [dict(_at(space.vocabulary, i)) for i in ix])


def cases(space: PlanSpace) -> st.SearchStrategy[Case]:
    """(plan, tail, mutations): what one fuzz example checks."""
    return st.tuples(tagged_plans(space), tails(space)).map(lambda t: (t[0][0], t[1], t[0][1]))
