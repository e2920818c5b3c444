"""Hypothesis properties tying the reference verifier to the optimized one.

* on the fuzzer's own plans over the shipped devices (`strategies.fuzz_cases`, the strategies
  `macoplanner fuzz` draws from), both verifiers give the same verdict and the same
  (kind, rule, step) violations, or both refuse the plan, and a rejected plan's prefix-closed
  violations survive appended steps;
* the same on random well-formed devices (`strategies.devices`), which reach corners the
  shipped specs do not (a fixed number of devices: `FUZZ_RANDOM_DEVICES`, default 1000);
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
    name, (plan, tail) = case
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
