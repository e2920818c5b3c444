"""Properties of the verifier (hypothesis).

* the two evaluators of a lowered condition agree on fully known states;
* every rule's verdict and earliest step agree with the LTLf reference semantics on the trace
  the rollout produces (and with the DFA's own `earliest_violation`);
* a plan rejected at step k stays rejected there under any extension (prefix-closed checks);
* unknown values fail closed: if some completion of an unknown value is rejected, so is the
  plan with the value unknown;
* random well-formed devices and plans never make the verifier crash.
"""

from __future__ import annotations

import functools
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from checker_support import compiled, ir
from macoplanner.checker.temporal import positions
from macoplanner.checker.verify import check
from macoplanner.compiler.ltlf import compile_dfa, holds
from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.compiled import CompileError, compile_device
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.compiler.semantics.plans import InputError, normalize_one
from macoplanner.compiler.semantics.rollout import SpecModelError
from macoplanner.compiler.semantics.values import UNKNOWN
from macoplanner.grammar.ltlf import parse_formula
from strategies import conditions, devices, plans

DEVICES = ("generator", "engine", "motor_drive")
# Each example rolls plans out and runs the reference evaluator: cap the CI profile's count.
CAPPED = settings(max_examples=min(settings().max_examples, 2500), deadline=None,
                  suppress_health_check=[HealthCheck.too_slow])


@functools.cache
def linked(name: str) -> LinkedDevice:
    return LinkedDevice(compiled(name))


@functools.cache
def alphabet(name: str) -> tuple[Action, ...]:
    """Every press, toggle position, a few rotate values, waits, moves and verifies."""
    ld = linked(name)
    sym = ld.cd.symbols
    out: list[Action] = []
    for c in sym.controls.values():
        out.append(normalize_one(ld, "move_to", c.name, None, None, None, None, ()))
        if "press" in c.actions:
            out.append(normalize_one(ld, "press", c.name, None, None, None, None, ()))
        positions_ = c.positions or (sym.slots[c.slot].values if c.slot is not None else ())
        if "toggle" in c.actions:
            out.extend(normalize_one(ld, "toggle", c.name, p, None, None, None, ())
                       for p in positions_)
        if "rotate" in c.actions and c.range is not None:
            lo, hi = c.range
            out.extend(normalize_one(ld, "rotate", c.name, v, None, None, None, ())
                       for v in (lo, (lo + hi) / 2, hi * 0.9))
    out.extend(Action("wait", seconds=s) for s in (1.0, 300.0))
    for text in {"engine": ["engine == RUNNING", "LED_HEAT == ON"],
                 "generator": ["LED_ON == OFF", "load == ON"],
                 "motor_drive": ["LED_READY == ON", "direction == OFF"]}[name]:
        out.append(normalize_one(ld, "verify", None, None, None, text, None, ()))
    return tuple(out)


def state_values(name: str) -> st.SearchStrategy[list[Any]]:
    slots = compiled(name).symbols.slots
    parts = []
    for s in slots:
        if s.type == "enum":
            parts.append(st.sampled_from(s.values))
        elif s.type == "bool":
            parts.append(st.booleans())
        else:
            lo, hi = s.range or (-100.0, 100.0)
            parts.append(st.one_of(st.sampled_from([lo, hi, (lo + hi) / 2]),
                                   st.floats(lo, hi, allow_nan=False)))
    return st.tuples(*parts).map(list)


@st.composite
def device_plan(draw: Any, max_steps: int = 8) -> tuple[str, list[Any], list[Action]]:
    name = draw(st.sampled_from(DEVICES))
    x0 = draw(state_values(name))
    acts = draw(st.lists(st.sampled_from(alphabet(name)), max_size=max_steps))
    return name, x0, acts


# ------------------------------------------------------------------ evaluators agree


@CAPPED
@given(st.data())
def test_python_and_kleene_evaluators_agree(data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(DEVICES))
    cd = compiled(name)
    expr = data.draw(conditions(ir(name)))
    lowered = C.Lowerer(cd.symbols, cd.units).lower(expr)
    s = data.draw(state_values(name))
    fast = C.compile_function(lowered)(s, C.NO_ACTION)
    assert fast is C.eval3(lowered, s) or fast == C.eval3(lowered, s)
    assert isinstance(fast, bool)


# ------------------------------------------------------------------ LTLf semantics


@functools.cache
def formula(name: str, rule: str) -> Any:
    return parse_formula(next(r.formula for r in compiled(name).rules if r.name == rule))


@CAPPED
@given(device_plan())
def test_rules_agree_with_the_reference_semantics(case: tuple[str, list[Any], list[Action]]
                                                  ) -> None:
    name, x0, acts = case
    ld = linked(name)
    result = check(ld, acts, x0)
    r = result.rollout
    letters = positions(ld.view(False), r)
    atoms = ld.cd.atoms
    trace = [{a.text for k, a in enumerate(atoms) if (b >> k) & 1} for b in letters]
    for rule in ld.cd.rules:
        reported = [f for f in result.findings if f.kind == "ltl" and f.rule == rule.name]
        f = formula(name, rule.name)
        if r.stopped is None:
            assert bool(reported) == (not holds(f, trace)), rule.name
        ev = compile_dfa(f).earliest_violation(trace)
        if r.stopped is not None:  # a prefix: only doomed prefixes are violations
            dfa = compile_dfa(f)
            states = dfa.run(trace)
            doomed = next((i for i, q in enumerate(states) if dfa.is_dead(q)), None)
            assert [x.step for x in reported] == ([] if doomed is None else [doomed + 1])
        elif ev is not None:
            assert [x.step for x in reported] == [min(ev + 1, len(acts))], rule.name


# ------------------------------------------------------------------ prefix closure


def _key(f: Any) -> tuple[str, str, int]:
    return (f.kind, f.rule, f.step)


@CAPPED
@given(device_plan(), st.lists(st.integers(0, 10_000), max_size=6))
def test_violations_before_the_end_survive_any_extension(
        case: tuple[str, list[Any], list[Action]], more: list[int]) -> None:
    name, x0, acts = case
    ld = linked(name)
    alpha = alphabet(name)
    extension = [alpha[i % len(alpha)] for i in more]
    short = check(ld, acts, x0)
    long = check(ld, acts + extension, x0)
    n = len(acts)
    kept = {_key(f) for f in short.findings if f.step < n or (f.kind != "ltl" and f.step == n)}
    assert kept <= {_key(f) for f in long.findings}
    if not short.accepted and any(f.step < n for f in short.findings):
        assert not long.accepted
    # and no rule is reported earlier in the longer plan than in the shorter one
    first = {(f.kind, f.rule): f.step for f in short.findings if f.step < n}
    for f in long.findings:
        if (f.kind, f.rule) in first:
            assert f.step == first[(f.kind, f.rule)]


# ------------------------------------------------------------------ fail-closed


@CAPPED
@given(device_plan(max_steps=5), st.data())
def test_unknown_values_fail_closed(case: tuple[str, list[Any], list[Action]],
                                    data: st.DataObject) -> None:
    name, x0, acts = case
    ld = linked(name)
    slots = ld.cd.symbols.slots
    finite = [i for i, s in enumerate(slots) if s.type in ("enum", "bool")]
    i = data.draw(st.sampled_from(finite))
    domain = slots[i].values if slots[i].type == "enum" else (False, True)
    unknown = list(x0)
    unknown[i] = UNKNOWN
    completions = []
    for v in domain:
        full = list(x0)
        full[i] = v
        completions.append(check(ld, acts, full))
    result = check(ld, acts, unknown)
    if any(not c.accepted for c in completions):
        assert not result.accepted
    if result.accepted:
        assert all(c.accepted for c in completions)


# ------------------------------------------------------------------ random devices


@settings(max_examples=min(settings().max_examples, 150), deadline=None,
          suppress_health_check=list(HealthCheck))
@given(st.data())
def test_random_devices_and_plans_never_crash(data: st.DataObject) -> None:
    device = data.draw(devices())
    try:
        cd = compile_device(device)
    except CompileError:
        return  # a generated device the checker refuses is a spec error, reported, not a crash
    ld = LinkedDevice(cd)
    from macoplanner.compiler.semantics import plans as P
    from macoplanner.compiler.semantics.abstraction import abstract

    plan = data.draw(plans(device))
    try:
        acts = P.normalize(ld, plan.steps)
        x0 = abstract(cd, plan.initial_state)
        result = check(ld, acts, x0)
    except (InputError, SpecModelError):
        return
    assert result.accepted == (not result.findings)
    assert [f.step for f in result.findings] == sorted(f.step for f in result.findings)
    assert all(0 <= f.step <= max(len(acts), 1) for f in result.findings)
