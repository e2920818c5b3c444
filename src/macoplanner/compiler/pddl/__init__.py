"""IR → PDDL: the device's action model, rules and Safety FSMs as a classical planning task.

The checker's rollout f̂ is the one semantics of what an action does, so the PDDL is not
re-derived from the spec text: `explore` walks the finite abstraction of the device from the
task's initial state with the checker itself (rollout, Safety-FSM replay, the rules' DFAs in
lock step), `abstraction` says which numbers matter (the thresholds the spec compares against)
and `grounding` which actions (one per primitive × control × useful value, one `wait` per
threshold it can reach). `learn` turns the explored transition relation into compact
conditions over the state predicates, `model` assembles the domain and problem (comments
name the rule and manual passage behind each precondition), `writer` prints them, `up` builds
the same task in unified-planning and reads files back, `diagnose` finds the rules that block
an unreachable goal. `command` is the `macoplanner export pddl` verb.

Nothing heavy is imported here: the CLI imports `command` while it builds its parser.
"""
