"""Hypothesis properties tying the reference verifier to the optimized one.

* on the fuzzer's own plans over the shipped devices (`strategies.fuzz_cases`, the strategies
  `macoplanner fuzz` draws from), both verifiers give the same verdict and the same
  (kind, rule, step) violations, or both refuse the plan, and a rejected plan's prefix-closed
  violations survive appended steps;
* the same on random well-formed devices (`strategies.devices`), which reach corners the
  shipped specs do not (a fixed number of devices: `FUZZ_RANDOM_DEVICES`, default 1000);
* each mutation operator of `fuzz_strategies.mutate` does to a shipped device's seeds what
  it claims (angle forms, emergency-only steps, safety facts, timer boundaries);
* the reference's earliest violation (and whether it is doomed) agrees with the LTLf engine's
  DFA on random formulas and traces (past operators included).

Sizes are tuned so that the "ci" profile (10,000 examples) runs in about a minute and a half.
"""

from __future__ import annotations

import os
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from macoplanner.checker.fuzz_check import Checks
from macoplanner.checker.reference import LtlRule, Unsupported
from macoplanner.compiler.ltlf import compile_dfa
from macoplanner.compiler.semantics.compiled import CompileError, compile_device
from strategies import PlanSpace, devices, fuzz_cases, fuzz_plans, plans
from test_fuzz import DEVICES, checks, space
from test_ltlf_strategies import formulas, traces

RANDOM_DEVICES = int(os.environ.get("FUZZ_RANDOM_DEVICES", "1000"))


@settings(suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(st.sampled_from(DEVICES).flatmap(lambda n: st.tuples(st.just(n), fuzz_cases(space(n)))))
def test_reference_and_optimized_verifier_agree(case: tuple[str, Any]) -> None:
    """Same outcome from both verifiers; a rejected plan's prefix-closed violations are
    still reported, at the same steps, once steps are appended."""
    name, (plan, tail, _) = case
    c = checks(name)
    failure, opt, detail = c.differential(plan)
    assert failure is None, failure.message
    if opt.kind != "result" or opt.verdict != "rejected":
        return
    found = c.extension(plan, opt, detail, tail)
    assert found is None, found.message


@given(formulas(max_depth=4), traces(max_size=8), st.booleans())
def test_earliest_violation_agrees_with_the_dfa(f: Any, trace: list[frozenset[str]],
                                                complete: bool) -> None:
    try:
        ref = LtlRule(f)
    except Unsupported:  # past over future: not used by the reference verifier
        return
    d = compile_dfa(f)
    states = d.run(trace)
    doomed = next((i for i, q in enumerate(states) if d.is_dead(q)), None)
    pos = d.earliest_violation(trace) if complete else doomed
    want = None if pos is None else (pos, pos == doomed)
    assert ref.violation(trace, complete) == want


@settings(max_examples=RANDOM_DEVICES, deadline=None, database=None,
          suppress_health_check=list(HealthCheck))
@given(st.data())
def test_verifiers_agree_on_random_devices(data: st.DataObject) -> None:
    """Random well-formed devices stress corners the shipped specs never reach (unbound
    positional controls, unitless parameters, odd wildcards). A fixed number of devices,
    each with fuzzer plans and schema-level random plans, whatever the profile: compiling a
    device costs far more than checking a plan."""
    device = data.draw(devices())
    try:
        cd = compile_device(device)
    except CompileError:
        return
    c = Checks(device, cd)
    fuzzed = fuzz_plans(PlanSpace(device, cd))
    cases = [data.draw(fuzzed) for _ in range(8)]
    cases += [data.draw(plans(device)).model_dump(exclude_none=True) for _ in range(2)]
    for plan in cases:
        failure, _, _ = c.differential(plan)
        assert failure is None, (plan, failure.message)


_SEEDED = st.sampled_from(DEVICES).flatmap(
    lambda n: st.tuples(st.just(n), st.integers(0, len(space(n).seeds) - 1)))
_ARGS = st.tuples(*[st.integers(0, 2**16 - 1)] * 3)


def _mutated(name: str, seed: int, kind: str, args: tuple[int, int, int]
             ) -> tuple[Any, dict[str, Any], dict[str, Any], bool]:
    import copy

    from macoplanner.checker.fuzz_strategies import mutate

    g = space(name)
    before = copy.deepcopy(g.seeds[seed])
    after = copy.deepcopy(before)
    return g, before, after, mutate(g, after, kind, *args)


@given(_SEEDED, _ARGS)
def test_the_angle_mutation_turns_positions_into_angles(seeded: tuple[str, int],
                                                        args: tuple[int, int, int]) -> None:
    """Every position step (or one, or one inserted) becomes a rotate by a number; form 0 is
    the position's own detent angle, which lands on the position the step named."""
    name, seed = seeded
    g, before, after, changed = _mutated(name, seed, "angle", args)
    assert changed and g.positional
    named = [s for s in before["steps"] if g.angle_forms(s)]
    turned = [(i, s) for i, s in enumerate(after["steps"])
              if s["action"] == "rotate" and isinstance(s["value"], float)
              and g.cd.symbols.controls[s["target"]].angles]
    assert turned
    assert len(after["steps"]) == len(before["steps"]) + (0 if named else 1)
    if args[1] == 0 and args[0] % 2 == 0 and named:  # every one at its detent
        for (i, s), old in zip(turned, named, strict=True):
            c = g.cd.symbols.controls[s["target"]]
            assert c.position_at(s["value"]) == old["value"], (i, s, old)


@given(_SEEDED, _ARGS)
def test_the_emergency_mutation_inserts_an_emergency_only_step(
        seeded: tuple[str, int], args: tuple[int, int, int]) -> None:
    name, seed = seeded
    g, before, after, changed = _mutated(name, seed, "emergency", args)
    assert changed  # every shipped device has an emergency stop
    at = args[1] % (len(before["steps"]) + 1)
    assert after["steps"][at] == g.emergency[args[0] % len(g.emergency)]
    assert after["steps"][:at] + after["steps"][at + 1:] == before["steps"]


def test_emergency_steps_cover_only_when_and_the_estop() -> None:
    """The generator's ESTOP press is declared `only when emergency`; the engine's ESTOP is
    released by a 45-degree twist, an action of its own."""
    assert {"action": "press", "target": "ESTOP"} in space("generator").emergency
    assert {"action": "rotate", "target": "ESTOP", "value": 45.0, "unit": "deg"} in \
        space("engine").emergency


@given(_SEEDED, _ARGS)
def test_the_fact_mutation_flips_sets_or_leaves_out_a_safety_fact(
        seeded: tuple[str, int], args: tuple[int, int, int]) -> None:
    name, seed = seeded
    g, before, after, changed = _mutated(name, seed, "fact", args)
    fact, values = g.facts[args[0] % len(g.facts)]
    was, now = before["initial_state"].get(fact), after["initial_state"].get(fact)
    others = {k: v for k, v in after["initial_state"].items() if k != fact}
    assert others == {k: v for k, v in before["initial_state"].items() if k != fact}
    how = args[1] % 3
    if how == 2:
        assert fact not in after["initial_state"]
    else:
        assert now in values
        if how == 0 and was in values:
            assert now != was  # flipped
    assert changed == (was != now or (fact in before["initial_state"])
                       != (fact in after["initial_state"]))


def test_facts_are_the_unknown_ones_and_the_booleans_safety_reads() -> None:
    names = {n for n, _ in space("generator").facts}
    assert {"compartment_ok", "estop_cause_corrected", "emergency"} <= names
    assert dict(space("laser").facts)["eyewear_worn"] == [False, True]


@given(_SEEDED, _ARGS)
def test_the_timer_mutation_lands_on_a_threshold(seeded: tuple[str, int],
                                                 args: tuple[int, int, int]) -> None:
    """A timer's start value, or a wait, exactly at or just off a threshold the spec compares
    a time variable with (or a `within` bound)."""
    name, seed = seeded
    g, before, after, changed = _mutated(name, seed, "timer", args)
    a, b, c = args
    if b % 3 == 0 and g.timer_values:
        var, value = g.timer_values[c % len(g.timer_values)]
        assert after["initial_state"][var] == value
    else:
        wait = {"action": "wait", "seconds": g.boundary_waits[c % len(g.boundary_waits)]}
        assert wait in after["steps"]
    assert changed == (after != before)


def test_timer_boundaries_include_the_manuals_thresholds() -> None:
    """The engine rests 30 s between crank attempts and times a `within 300 s` stop."""
    g = space("engine")
    assert {30.0, 29.99, 30.01, 300.0, 299.99, 300.01} <= set(g.boundary_waits)
    assert any(v == "30 s" for _, v in g.timer_values)
