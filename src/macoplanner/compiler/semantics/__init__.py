"""The executable semantics of a device: the one lowering of the IR.

`compiled` turns a device's IR into plain data once (names resolved by `compiler.symbols`,
conditions lowered by `conditions`, units converted by pint at compile time, LTLf rules
translated to DFA tables); `linked` binds the generated evaluators; `rollout` is the action
model f̂ that every consumer steps — the checker's verdicts, the PDDL exploration, the
semantic lint and the simulator's expectations — so they cannot drift apart. `plans` and
`abstraction` read the outside documents (plans, tasks, states) against a compiled device.

Importing this package is cheap: it imports none of its modules.
"""
