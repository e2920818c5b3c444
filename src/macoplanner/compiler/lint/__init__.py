"""`macoplanner lint`: parse spec files and prove what can be proved without running anything.

`checks.static_checks` runs the static checks (names, types, units, domains, FSM structure,
procedures, tests, provenance, layout); `command.run_lint` is the CLI verb. Semantic checks
(automata, z3, procedure replay) plug in as `lint/semantic.py` with
`semantic_checks(load_result) -> list[Diagnostic]`; lint calls it when it exists, unless
`--no-semantic`, and only on specs with no static error (the semantic layer may then rely on
every name resolving and every value fitting its type).
"""
