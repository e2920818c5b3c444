"""Every diagnostic code, in one table: `lint --explain CODE` and SARIF rule metadata read it.

Codes are stable: tests, CI configurations and users' suppressions refer to them.
E0xx: spec text (syntax, names, types); E04x: provenance; E05x: layout; E06x: semantics;
E07x: the manual audit; E1xx: plans, tasks and state documents.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Code:
    code: str
    name: str
    severity: str
    summary: str
    explanation: str


_TABLE: list[tuple[str, str, str, str, str]] = [
    ("E001", "syntax-error", "error", "the text does not follow the grammar",
     "The spec file could not be parsed. The message names the token found and the tokens that "
     "could follow at that point. Fix the text at the caret; the parser continues after the "
     "error where it can, so later errors may be consequences of the first."),
    ("E002", "unreadable-file", "error", "a spec, manual or included file cannot be read",
     "The file does not exist, is not readable, or is not UTF-8 text."),
    ("E003", "bad-include", "error", "an include names a file of another device or itself",
     "`include \"x.maco\"` pulls device blocks of the same device from another file. The "
     "included file must exist and declare the same device."),
    ("E004", "bad-formula", "error", "an LTLf formula does not parse",
     "The formula of `rule ID = ...` must follow the LTLf syntax of docs/spec-language.md: operators "
     "! & | -> <-> X WX F G U R W Y O H S, atoms that are comparisons, names or action "
     "patterns."),
    ("E010", "undefined-name", "error", "a name is used but never declared",
     "Every state variable, control, mode, procedure, rule, parameter and manual alias must be "
     "declared in the device. The help line suggests the closest declared name."),
    ("E011", "duplicate-name", "error", "a name is declared twice",
     "Names of states, controls, modes, FSMs, procedures, safety clauses, parameters, rules and "
     "tests share one namespace per device (enum values have their own)."),
    ("E012", "not-a-value", "error", "a value does not belong to the variable or control",
     "An enum variable or a positional control was compared with, assigned or set to a value "
     "that is not one of its declared values or positions; or a constant number assigned to a "
     "variable (an effect `set x = 5 s`, a test's `given`, a step's rotate value) lies outside "
     "its range after unit conversion."),
    ("E013", "type-mismatch", "error", "a comparison or assignment mixes types",
     "Booleans compare with true/false, enums with their values, numbers with numbers; ordering "
     "operators (< <= > >=) apply to numbers only; a condition must be boolean (a bare name is "
     "a bool variable or a mode); action patterns are atoms of rules, safety clauses and FSM "
     "triggers, not of state conditions; `+=`/`-=` need a number variable."),
    ("E014", "unit-mismatch", "error", "a quantity has a unit of the wrong dimension",
     "Quantities are compared after unit conversion (5 min == 300 s). A unit of another "
     "dimension (seconds against millimetres), or an unknown unit, is an error."),
    ("E015", "bad-interval", "error", "an interval is empty or inverted",
     "An interval [l, r] needs l <= r; a parameter's nominal value must lie inside it and its "
     "tolerance must be non-negative."),
    ("E016", "default-out-of-range", "error", "a default lies outside its variable's domain",
     "The default of a number variable must lie inside its range; the default of an enum must "
     "be one of its values."),
    ("E017", "wrong-control-kind", "error", "an action does not fit the control's kind",
     "press applies to buttons, e-stops and key switches; toggle to switches, selectors and "
     "key switches; rotate to knobs, selectors, key switches and controls that declare a "
     "`rotation` range; LEDs, displays, sensors and read-only controls accept no action "
     "(move_to and verify apply to every control). A toggle value must be a position of the "
     "control, a rotate value a position or a number in the control's unit and range."),
    ("E018", "bad-binding", "error", "a control's binding does not fit its domain",
     "`bind VAR` makes the control's setting the state variable VAR: positions must equal the "
     "enum's values, a knob binds a number variable of a compatible unit."),
    ("E019", "bad-control", "error", "a control's declaration does not fit its kind",
     "Switches, selectors and key switches need positions `{A, B}` (or a binding to an enum "
     "variable); knobs need a range `[l, r] unit` (or a binding to a number variable); an LED "
     "needs `lit when C` and a display `shows VAR`; `lit` and `shows` belong to LEDs and "
     "displays/sensors only, positions to positional kinds only; a size must be positive."),
    ("E020", "unreachable-mode", "warning", "an FSM mode cannot be reached from the initial mode",
     "No sequence of the FSM's transitions leads from its initial mode to this mode."),
    ("E021", "overlapping-modes", "error", "two modes of one FSM can hold at once",
     "The modes of an FSM must be mutually exclusive over the typed state space; the witness "
     "shows a state in which both predicates hold."),
    ("E022", "uncovered-state", "warning", "some states belong to no mode of an FSM",
     "A state satisfying the witness is in no mode of the FSM, so the FSM cannot judge mode "
     "changes from it."),
    ("E023", "bad-fsm", "error", "an FSM refers to something that is not a mode",
     "FSM transitions go between declared modes; the initial mode must be declared."),
    ("E024", "cyclic-mode", "error", "a mode is defined in terms of itself",
     "A mode predicate may use other modes as boolean atoms, but the definitions must not form "
     "a cycle (A = B & x, B = A): such a mode has no meaning."),
    ("E030", "unknown-control-in-procedure", "error", "a procedure step names an unknown control",
     "Every control a procedure step acts on must be declared in the device."),
    ("E031", "bad-step-reference", "error", "a step number names no step",
     "`guard C then goto N` must name a step of the same procedure, and `expect rejected { "
     "RULE at N }` a step of the test (1-based); step numbers of a procedure must be unique."),
    ("W034", "permissive-default", "warning",
     "a fact a constraint needs is assumed to hold by default",
     "A boolean state variable that defaults to true, that an action's `requires`, a safety "
     "clause, an FSM guard or a rule reads as the permitting value, and that the panel does "
     "not show (no binding, display or LED reads it), lets every plan pass as if the check had "
     "been made. Declare it `= unknown`: the checker then rejects until the state confirms it."),
    ("W040", "missing-provenance", "warning", "an item has no manual provenance",
     "Every compiled item should cite its manual: `@alias:LINE-LINE \"quote\"`."),
    ("E041", "provenance-out-of-range", "error", "a provenance span lies outside the manual",
     "The cited lines must exist in the manual file."),
    ("E042", "quote-not-found", "error", "the quoted text is not in the cited lines",
     "The quote must appear in the cited lines of the manual (whitespace and line breaks are "
     "normalized, nothing else)."),
    ("E043", "unknown-manual", "error", "a provenance names an undeclared manual alias",
     "Declare manuals with `manual ALIAS \"path\"` and cite them as `@ALIAS:LINES`."),
    ("E050", "overlapping-controls", "error", "two controls overlap on the panel",
     "The layout rectangles (or circles) of two controls intersect; a robot could not tell them "
     "apart. A control with `at X, Y` (its centre) and `size W x H` occupies a W x H rectangle, "
     "or a circle of diameter W when round (`size D`, `shape round`, a mushroom e-stop); "
     "lengths are compared in millimetres after unit conversion, and touching is allowed. A "
     "control declared `relation A part_of B` (an LED inside an illuminated button) may lie "
     "inside B."),
    ("E060", "unsatisfiable-rule", "error", "a rule can never be satisfied",
     "No finite trace satisfies the rule, so every plan would be rejected."),
    ("E061", "unsatisfiable-spec", "error", "the rules and the FSM admit no legal trace",
     "From the initial state no plan satisfies all rules together with the Safety FSM."),
    ("W062", "vacuous-rule", "warning", "a rule's trigger can never hold",
     "The rule's antecedent is unsatisfiable under the state types, so the rule never "
     "constrains anything."),
    ("W063", "redundant-rule", "warning", "a rule is implied by the other rules",
     "The rule's language includes the intersection of the other rules' languages."),
    ("E064", "overlapping-guards", "error", "FSM guards overlap for one trigger",
     "Two transitions from the same mode with the same trigger have guards that can hold at "
     "once, so the FSM is nondeterministic."),
    ("E065", "procedure-rejected", "error", "a manual procedure violates the spec's rules",
     "Run from its precondition state, the procedure is rejected by the verifier: the spec "
     "contradicts the manual. Both sources are reported."),
    ("E066", "action-model-error", "error", "the action model cannot be executed",
     "Rolling a plan out met a step the action model cannot perform: two effects set one "
     "variable to different values at once, `=` and `+=` on one variable in one step, or "
     "automatic transitions that never reach a fixpoint (a cycle). The spec is at fault, "
     "not the plan."),
    ("W070", "uncited-manual-statement", "warning", "a safety-relevant manual statement is not cited",
     "`lint --audit` extracts every safety-relevant statement of the device's manuals "
     "(WARNING/CAUTION/DANGER/NOTE blocks, interlock and permitted-transition table rows, "
     "sentences with never, do not, only, must, before, after, until, within, at least, at "
     "most, and numeric limits and durations) and reports each one that no rule, safety "
     "clause, FSM row, action, procedure, parameter, control or relation cites (a state "
     "variable's citation does not count). Cite it from the item that keeps it, or record "
     "why none is needed: `waive @alias:LINE \"quote\" because \"reason\"`."),
    ("E071", "bad-waiver", "error", "a justification covers no, or several, statements, or says "
     "nothing",
     "A `waive` covers exactly one statement the manual audit extracts (one block, table row "
     "or sentence: no blanket justifications), and its reason says specifically why no item "
     "needs to keep it: an empty reason, fewer than four words, the quote repeated, or "
     "generic words only (\"not applicable\", \"no rule needed\") are rejected."),
    ("W072", "needless-waiver", "warning", "a justified statement is cited anyway",
     "The statement a `waive` covers is cited by an item of the spec, or waived by another "
     "waiver: one of the two is wrong or redundant."),
    ("E100", "invalid-json", "error", "the document is not valid JSON",
     "Plans, tasks and state documents are JSON objects."),
    ("E101", "schema-error", "error", "the document does not follow its schema",
     "Unknown keys, missing fields and wrong types are errors, never ignored."),
    ("E102", "unknown-device", "error", "the document names a device the specs lack", ""),
    ("E103", "unknown-control", "error", "a step names an unknown control", ""),
    ("E104", "unknown-state", "error", "a state document names an unknown state variable", ""),
    ("E105", "bad-value", "error", "a value is outside the control's positions or the range", ""),
]

CODES: dict[str, Code] = {row[0]: Code(*row) for row in _TABLE}


def explain(code: str) -> str | None:
    c = CODES.get(code.upper())
    if c is None:
        return None
    return f"{c.code} ({c.name}, {c.severity}): {c.summary}\n\n{c.explanation}".rstrip()
