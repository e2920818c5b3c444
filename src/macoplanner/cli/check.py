"""`macoplanner check PLAN.json --specs DIR [--device NAME] [--state STATE.json]
[--format human|json|sarif] [--trace] [--no-cache]`.

Exit 0: accepted; 1: rejected; 2: the plan, the state document or the specs cannot be used
(with `file:line:col` diagnostics, codes E100–E105); 3: internal error (never a verdict).
At module level only argparse and the shared verb layer are imported; the verifier is imported
inside `run`, so registering the verb costs nothing.
"""

from __future__ import annotations

import argparse

from macoplanner.cli.common import WITH_SARIF, ExitCode, add_format, add_now


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("plan", metavar="PLAN.json", help="the plan to verify")
    p.add_argument("--specs", required=True, metavar="DIR", action="append",
                   help="spec folder or file (repeatable)")
    p.add_argument("--device", metavar="NAME",
                   help="the device the plan is for (must agree with the plan's 'device')")
    p.add_argument("--state", metavar="STATE.json",
                   help="state document or device memory; overrides the plan's initial_state")
    add_format(p, WITH_SARIF)
    add_now(p)
    p.add_argument("--trace", action="store_true",
                   help="print the rollout: state per step and trace labels (to stderr unless "
                   "the format is human)")
    p.add_argument("--no-cache", action="store_true",
                   help="compile the specs afresh, without the on-disk cache")


def run(args: argparse.Namespace) -> int:
    import sys

    from macoplanner.compiler.semantics import plans
    from macoplanner.compiler.semantics.cache import UnknownDevice, load_devices
    from macoplanner.compiler.semantics.plans import InputError, Issue

    plan, plan_text = plans.load_plan(args.plan)
    if args.device is not None and args.device != plan.device:
        raise InputError([Issue("E102", f"the plan is for device '{plan.device}', but "
                                f"--device says '{args.device}'", ("device",))],
                         args.plan, plan_text)
    try:
        devices = load_devices(args.specs, only=plan.device, use_cache=not args.no_cache)
    except UnknownDevice as e:
        raise e.located(args.plan, plan_text) from None
    cd = devices[plan.device]
    from macoplanner.compiler.semantics.linked import LinkedDevice

    linked = LinkedDevice(cd)
    try:
        actions = plans.normalize(linked, plan.steps)
    except InputError as e:
        raise e.located(args.plan, plan_text) from None
    x0 = _initial(cd, plan, args, plan_text)
    from macoplanner.checker.verify import check
    from macoplanner.compiler.semantics.rollout import SpecModelError

    try:
        result = check(linked, actions, x0)
    except SpecModelError as e:
        from macoplanner.grammar.diagnostics import Diagnostic, SpecError

        d = Diagnostic(cd.files[0] if cd.files else args.specs[0], 1, 1, 1, 2, "error", "E066",
                       f"{cd.name}: the action model cannot be executed: {e}")
        raise SpecError([d]) from None
    from macoplanner.checker import report

    if args.format == "json":
        text = report.render_json(result)
    elif args.format == "sarif":
        text = report.render_sarif(result, args.plan, plan_text)
    else:
        text = report.render_human(result, actions, args.plan, trace=args.trace)
    if args.trace and args.format != "human":
        sys.stderr.write("\n".join(report.trace_lines(result)) + "\n")
    sys.stdout.write(text)
    return ExitCode.OK if result.accepted else ExitCode.NO


def _initial(cd: object, plan: object, args: argparse.Namespace, plan_text: str) -> object:
    """Abs() of the plan's initial_state and the --state document; errors located in the
    file they come from."""
    from macoplanner.compiler.semantics import plans
    from macoplanner.compiler.semantics.abstraction import abstract
    from macoplanner.compiler.semantics.plans import InputError

    doc = None
    state_text = None
    if args.state:
        state_text, doc = plans.read_json(args.state)
    try:
        return abstract(cd, plan.initial_state, doc,  # type: ignore[arg-type, attr-defined]
                        now=args.now)
    except InputError as e:
        mine = [i for i in e.issues if i.path[:1] == ("initial_state",)]
        if mine:
            raise InputError(mine, args.plan, plan_text) from None
        raise InputError(e.issues, args.state, state_text) from None
