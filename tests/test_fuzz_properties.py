"""Hypothesis properties tying the reference verifier to the optimized one.

* on random plans over the shipped devices (seeds of the fuzzer and random steps of each
  device's vocabulary, from random initial states), both verifiers give the same verdict and
  the same (kind, rule, step) violations, or both refuse the plan, and a rejected plan's
  prefix-closed violations survive appended steps;
* the same on random well-formed devices (`strategies.devices`), which reach corners the
  shipped specs do not (a fixed number of devices: `FUZZ_RANDOM_DEVICES`, default 1000);
* the reference's earliest violation (and whether it is doomed) agrees with the LTLf engine's
  DFA on random formulas and traces (past operators included).

Sizes are tuned so that the "ci" profile (10,000 examples) runs in about a minute and a half.
"""

from __future__ import annotations

import functools
import os
import random
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from macoplanner.checker.fuzz_check import Checks
from macoplanner.checker.fuzz_gen import Generator
from macoplanner.checker.reference import LtlRule, Unsupported
from macoplanner.compiler.ltlf import compile_dfa
from macoplanner.compiler.semantics.compiled import CompileError, compile_device
from macoplanner.grammar.loader import load_spec
from strategies import devices, plans
from test_ltlf_strategies import formulas, traces

ROOT = Path(__file__).resolve().parent.parent
DEVICES = ("engine", "generator", "laser", "motor_drive")
RANDOM_DEVICES = int(os.environ.get("FUZZ_RANDOM_DEVICES", "1000"))


@functools.cache
def _spec() -> Any:
    return load_spec([ROOT / "specs"]).spec


@functools.cache
def setup(name: str) -> tuple[Generator, Checks]:
    device = _spec().device(name)
    cd = compile_device(device)
    return Generator(device, cd, random.Random(0)), Checks(device, cd)


def _values(gen: Generator, var: str) -> list[Any]:
    info = gen.vars[var]
    if info.type == "enum":
        return list(info.values)
    if info.type == "bool":
        return [False, True]
    return gen.numbers(var)


@st.composite
def device_plans(draw: Any) -> tuple[str, dict[str, Any]]:
    name = draw(st.sampled_from(DEVICES))
    gen, _ = setup(name)
    if draw(st.booleans()):
        seed = draw(st.sampled_from(gen.seeds))
        cut = draw(st.integers(0, len(seed["steps"])))
        steps = seed["steps"][:cut]
        state = dict(seed["initial_state"])
    else:
        steps, state = [], {}
    steps = steps + draw(st.lists(st.sampled_from(gen.vocabulary), max_size=6))
    for var in draw(st.lists(st.sampled_from(sorted(gen.vars)), max_size=3, unique=True)):
        state[var] = draw(st.sampled_from(_values(gen, var)))
    return name, gen.plan(state, steps)


@settings(suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(device_plans(), st.data())
def test_reference_and_optimized_verifier_agree(case: tuple[str, dict[str, Any]],
                                                data: st.DataObject) -> None:
    """Same outcome from both verifiers; a rejected plan's prefix-closed violations are
    still reported, at the same steps, once steps are appended."""
    name, plan = case
    gen, checks = setup(name)
    failure, opt, detail = checks.differential(plan)
    assert failure is None, failure.message
    if opt.kind != "result" or opt.verdict != "rejected":
        return
    tail = data.draw(st.lists(st.sampled_from(gen.vocabulary), min_size=1, max_size=3))
    found = checks.extension(plan, opt, detail, tail)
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
    checks = Checks(device, cd)
    gen = Generator(device, cd, random.Random(data.draw(st.integers(0, 2**16))))
    stream = gen.plans()
    cases = [next(stream) for _ in range(8)]
    cases += [data.draw(plans(device)).model_dump(exclude_none=True) for _ in range(2)]
    for plan in cases:
        failure, _, _ = checks.differential(plan)
        assert failure is None, (plan, failure.message)
