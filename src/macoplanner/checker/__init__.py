"""The plan verifier: symbolic rollout, trace labeling, LTLf/FSM/precondition checks, reports.

Every candidate plan is rolled out on the device's action model (`rollout`), labelled with
pre-action state semantics (`labeling`), and checked against every precondition, safety
clause, parameter, LTLf rule and Safety FSM of the spec (`verify`); a plan is accepted only if
all of them pass, and any doubt (an unknown value, an internal error) rejects it.

Importing this package is cheap: submodules are imported where they are used, so the CLI can
register `check` and `test` without loading the verifier.
"""
