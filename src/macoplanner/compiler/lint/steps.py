"""Procedures (T) and the tests written inside specs: the steps and what they refer to.

A procedure step acting on an unknown control is E030 (the manual and the spec disagree on the
panel); a `goto` or an expected violation naming no step is E031. Test expectations name a rule,
safety clause, FSM, procedure or parameter, or one of the violation kinds that have no id.
"""

from __future__ import annotations

from macoplanner.compiler.lint.context import Lint
from macoplanner.compiler.lint.types import Types
from macoplanner.compiler.semantics.types import VType
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import model as M

# Violation kinds a test may expect without naming an item (the check report, docs/formats.md).
LITERAL_EXPECTATIONS = ("precondition", "verify", "parameter")


def check_procedures(lint: Lint, types: Types) -> None:
    for p in lint.device.procedures:
        types.condition(p.pre)
        types.condition(p.post)
        indices: dict[int, M.ProcStep] = {}
        for s in p.steps:
            if s.index in indices:
                lint.report("E011", lint.first_line(s.span), f"step {s.index} of {p.name} is "
                            "numbered twice", "number the steps 1, 2, 3, ...")
            indices.setdefault(s.index, s)
        for s in p.steps:
            _step(lint, types, p, s, indices)


def _step(lint: Lint, types: Types, p: M.Procedure, s: M.ProcStep,
          indices: dict[int, M.ProcStep]) -> None:
    types.call(s.action, "E030")
    for cond in (s.when, s.pre, s.post):
        types.condition(cond)
    if s.retry_every is not None:
        q = s.retry_every
        t = VType("number", unit="s", what="a retry interval")
        if types.unit_known(q.unit, q.span):
            types.same_dim(t, q)
    if s.guard is None:
        return
    types.condition(s.guard.condition)
    b = s.guard.branch
    if b.kind == "goto" and b.step not in indices:
        lint.report("E031", lint.at(s, "branch"),
                    f"{p.name} has no step {b.step}",
                    f"its steps are {', '.join(str(i) for i in sorted(indices))}")
    if b.kind == "run" and b.procedure is not None and \
            not any(q.name == b.procedure for q in lint.device.procedures):
        lint.report("E010", lint.at(s, "branch"),
                    f"undefined procedure '{b.procedure}'",
                    lint.suggest(b.procedure, lint.symbols.names("procedure")))


def expectation_ids(lint: Lint) -> list[str]:
    """Ids a test may expect a violation of."""
    return lint.symbols.names("rule", "safety", "fsm", "procedure", "parameter") + list(
        LITERAL_EXPECTATIONS)


def check_tests(lint: Lint, types: Types) -> None:
    ids = expectation_ids(lint)
    for t in lint.device.tests:
        for name, value in t.given.items():
            _given(lint, types, t, name, value)
        for call in t.steps:
            types.call(call, "E010")
        if t.run is not None and not any(p.name == t.run for p in lint.device.procedures):
            lint.report("E010", lint.at(t, "run"),
                        f"undefined procedure '{t.run}'",
                        lint.suggest(t.run, lint.symbols.names("procedure")))
        for ev in t.expected:
            if ev.rule not in ids:
                lint.report("E010", lint.at(ev, "rule"),
                            f"'{ev.rule}' is not a rule, safety clause, fsm, procedure or "
                            "parameter", lint.suggest(ev.rule, ids))
            if ev.step < 1 or (t.steps and t.run is None and ev.step > len(t.steps)):
                lint.report("E031", lint.at(ev, "step"),
                            f"the test {t.name} has no step {ev.step}",
                            f"it has {len(t.steps)} step{'s' if len(t.steps) != 1 else ''}, "
                            "numbered from 1")


def _given(lint: Lint, types: Types, t: M.SpecTest, name: str,
           value: X.Ref | X.BoolLit | X.Quantity) -> None:
    where = lint.at(t, f"given.{name}")
    s = lint.symbols.get(name)
    settable = s is not None and (s.kind == "state" or (s.kind == "control" and s.var))
    if s is None or not settable or s.domain is None:
        pool = lint.symbols.names("state") + [c.name for c in lint.device.controls
                                              if lint.symbols.get(c.name).var]
        if s is None:
            lint.report("E010", where, f"undefined state variable '{name}'",
                        lint.suggest(name, pool))
        else:
            lint.report("E010", where, f"'{name}' is not a state variable",
                        f"it is a {s.kind}; given sets state variables and control settings")
        return
    d = s.domain
    types.fits(VType(d.type, d.values, d.unit, d.range, name), value, check_range=True)
