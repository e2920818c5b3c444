"""E060, W062, W063, E061: the temporal rules as languages over consistent letters.

* E060 unsatisfiable rule: no consistent trace satisfies it (every plan would be rejected).
* W062 vacuous rule: every consistent trace satisfies it, typically because its trigger (the
  antecedent of `G(a -> b)`, the `when` of a forbid, the `after` of a response or absence,
  the action of a precedence) can never hold under the state types.
* W063 redundant rule: the intersection of the other rules' languages is included in the
  rule's language. Rules are tried last to first and a redundant rule leaves the pool, so of
  two equivalent rules only the later one is reported; the message names a minimal set of
  rules that imply it.
* E061 unsatisfiable spec: no trace from the initial state satisfies all rules. The empty
  plan accepted by the verifier (rules, FSMs and all) is the usual witness; otherwise the
  rules' product over consistent letters, with the first letter fixed by the initial state,
  is searched. Only an empty product is reported: it proves that no plan can pass, whereas a
  failed search for a concrete plan (timers, numbers) would prove nothing. The Safety FSMs
  are not part of that search (their mode changes come from the action model); they can
  reject only plans with steps, so they never make the empty plan fail.
"""

from __future__ import annotations

from typing import Any

from macoplanner.compiler.lint.semantic_automata import (
    SearchLimit,
    counterexample,
    implied_counterexample,
    joint_witness,
    witness,
)
from macoplanner.compiler.lint.semantic_context import DeviceContext
from macoplanner.compiler.ltlf import DFA, bdd_backend
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import ltlf as ast
from macoplanner.ir_schema import model as M


def check_rules(ctx: DeviceContext) -> None:
    rules = [r for r in ctx.device.rules if r.name in ctx.dfas]
    C = ctx.letters.constraint
    unsatisfiable: list[M.Rule] = []
    live: list[M.Rule] = []
    for r in rules:
        d = ctx.dfas[r.name]
        if witness(d, C, C) is None:
            _unsatisfiable(ctx, r, d)
            unsatisfiable.append(r)
        elif counterexample(d, C, C) is None:
            _vacuous(ctx, r)
        else:
            live.append(r)
    _redundant(ctx, live)
    if not unsatisfiable:  # an unsatisfiable rule already rejects every plan
        _spec_satisfiable(ctx, live)


# ------------------------------------------------------------------ E060


def _unsatisfiable(ctx: DeviceContext, r: M.Rule, d: DFA) -> None:
    b = bdd_backend.guard_manager()
    raw = witness(d, b.true, b.true)
    help = "no finite trace satisfies its formula"
    if raw is not None:
        bad = next((u for u in raw if not ctx.letters.is_consistent(u)), None)
        if bad is None:
            help = ("it is satisfiable only by traces whose positions combine atoms that no "
                    "state and action of the device can produce together")
        else:
            help = (f"a satisfying trace needs a position with "
                    f"{ctx.letters.explain(ctx.letters.pick(bad) or ())}, which no state and "
                    "action of the device can produce together")
    ctx.lint.report("E060", ctx.lint.item_name(r), f"rule {r.name} can never be satisfied: "
                    "every plan would violate it", help)


# ------------------------------------------------------------------ W062


def _vacuous(ctx: DeviceContext, r: M.Rule) -> None:
    trig = trigger(r, ctx.formulas[r.name])
    if trig is not None and (_bdd_of(trig[1]) & ctx.letters.constraint) == \
            bdd_backend.guard_manager().false:
        ctx.lint.report("W062", ctx.lint.item_name(r),
                        f"rule {r.name} is vacuous: its trigger `{trig[0]}` can never hold",
                        "no state of the declared types, with any action of the device, "
                        "makes it true, so the rule constrains nothing")
        return
    ctx.lint.report("W062", ctx.lint.item_name(r),
                    f"rule {r.name} is vacuous: every trace the device can produce satisfies "
                    "it", "over the states and actions the device allows, the rule never "
                    "rejects anything; check that it says what the manual means")


def trigger(r: M.Rule, f: ast.Formula) -> tuple[str, ast.Formula] | None:
    """The rule's trigger as (text, propositional formula), where it has one: read from the
    template's arguments; a raw formula has one when it reads `G(a -> ...)`."""
    def of(e: X.Expr) -> tuple[str, ast.Formula]:
        return X.to_text(e), ast.from_condition(e)

    if r.template == "forbid":  # the `when` together with the forbidden action
        p, e = r.args
        return f"{X.to_text(e)} & {X.to_text(p)}", ast.And(of(e)[1], of(p)[1])
    if r.template in ("precedence", "precedence_first"):
        return of(r.args[1])
    if r.template in ("response", "response_within", "next", "absence"):
        return of(r.args[0])
    if r.template == "invariant":
        return of(r.args[0].left) if isinstance(r.args[0], X.Implies) else None
    if isinstance(f, ast.Always) and isinstance(f.a, ast.Implies) and _propositional(f.a.a):
        return ast.to_text(f.a.a), f.a.a
    return None


def _propositional(f: ast.Formula) -> bool:
    if isinstance(f, ast.Atom | ast.Top | ast.Bottom):
        return True
    if isinstance(f, ast.Not | ast.And | ast.Or | ast.Implies | ast.Iff):
        return all(_propositional(c) for c in f.children)
    return False


def _bdd_of(f: ast.Formula) -> Any:
    b = bdd_backend.guard_manager()
    if isinstance(f, ast.Top):
        return b.true
    if isinstance(f, ast.Bottom):
        return b.false
    if isinstance(f, ast.Atom):
        return bdd_backend.guard_var(f.text)
    if isinstance(f, ast.Not):
        return ~_bdd_of(f.a)
    x, y = _bdd_of(f.a), _bdd_of(f.b)  # type: ignore[attr-defined]
    if isinstance(f, ast.And):
        return x & y
    if isinstance(f, ast.Or):
        return x | y
    if isinstance(f, ast.Implies):
        return ~x | y
    return (x & y) | (~x & ~y)


# ------------------------------------------------------------------ W063


def _redundant(ctx: DeviceContext, live: list[M.Rule]) -> None:
    C = ctx.letters.constraint
    try:
        if len(live) < 2 or joint_witness([ctx.dfas[r.name] for r in live], C, C) is None:
            return  # rules that no trace satisfies together imply anything: E061 says so
    except SearchLimit:
        return
    pool = list(live)
    for r in reversed(live):
        others = [o for o in pool if o is not r]
        if not others or r.within is not None:  # its automaton lacks the time bound
            continue
        try:
            implied = implied_counterexample([ctx.dfas[o.name] for o in others],
                                             ctx.dfas[r.name], C) is None
        except SearchLimit:
            continue
        if not implied:
            continue
        pool.remove(r)
        core = _shrink(others, lambda rs, r=r: _implies(ctx, rs, r))
        names = ", ".join(o.name for o in core)
        related = [f"implied by rule {o.name}, at {_where(o)}" for o in core]
        ctx.lint.report("W063", ctx.lint.item_name(r),
                        f"rule {r.name} is redundant: it is implied by {names}",
                        "every trace the device can produce that satisfies "
                        f"{'it' if len(core) == 1 else 'them'} satisfies {r.name} too; remove "
                        "the rule or check that it says what the manual means", related)


def _implies(ctx: DeviceContext, rules: list[M.Rule], r: M.Rule) -> bool:
    if not rules:
        return False
    try:
        return implied_counterexample([ctx.dfas[o.name] for o in rules], ctx.dfas[r.name],
                                      ctx.letters.constraint) is None
    except SearchLimit:
        return False


def _shrink(rules: list[M.Rule], still: Any) -> list[M.Rule]:
    """A minimal sublist (in order) for which `still` holds, by one-at-a-time removal."""
    core = list(rules)
    for x in list(rules):
        trial = [y for y in core if y is not x]
        if trial and still(trial):
            core = trial
    return core


def _where(item: M.Item) -> str:
    s = item.span
    return f"{s.file}:{s.line}" if s is not None else "?"


# ------------------------------------------------------------------ E061


def _spec_satisfiable(ctx: DeviceContext, rules: list[M.Rule]) -> None:
    if not rules:
        return
    from macoplanner.compiler.semantics.abstraction import abstract

    x0 = abstract(ctx.cd).values
    if ctx.verify(ctx.linked, [], x0).accepted:
        return
    first = ctx.letters.at_state(x0) & ctx.letters.constraint
    rest = ctx.letters.constraint
    try:
        if joint_witness([ctx.dfas[r.name] for r in rules], first, rest) is not None:
            return
        core = _shrink(rules, lambda rs: joint_witness([ctx.dfas[r.name] for r in rs],
                                                       first, rest) is None)
    except SearchLimit:
        return
    names = ", ".join(r.name for r in core)
    ctx.lint.report("E061", ctx.device_name(),
                    f"device {ctx.device.name}: no plan satisfies all rules from the initial "
                    "state", f"from the spec's default state no trace of consistent states and "
                    f"actions satisfies {names} together",
                    [f"rule {r.name}, at {_where(r)}" for r in core])
