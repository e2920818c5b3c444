"""The plan verifier: one verdict per plan, reports, spec-test runs, the reference, fuzzing.

`verify` walks a plan through the lowering's action model (`compiler.semantics.rollout`:
preconditions, safety clauses, verify steps, parameters), replays the Safety FSMs and reads
the labelled trace with every LTLf rule's DFA (`temporal`); a plan is accepted only if all of
them pass, and any doubt (an unknown value, an internal error) rejects it. `report` renders
the result, `feedback` turns it into a repair prompt, `testrun` runs the tests written in
specs. `reference/` is an independent, plain reading of the same semantics over the IR
alone, and the `fuzz_*` modules compare the two on plans hypothesis draws.

Importing this package is cheap: submodules are imported where they are used, so the CLI can
register `check` and `test` without loading the verifier.
"""
