"""The typed IR: I = (T, S, P, G) plus states, controls, the action model, modes and FSMs.

The IR is the hub of the system (docs/design.md): the checker, the PDDL exporter, retrieval and
the simulator read it, none reads spec text. Every item keeps the span it was parsed from
(`span`) and its manual provenance ℓ(i) (`provenance`).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from macoplanner.ir_schema.expr import BoolLit, Expr, Operand, Pattern, Quantity, Ref
from macoplanner.ir_schema.ltlf import Formula
from macoplanner.ir_schema.span import Span


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class _Named(_Model):
    """Where the names an item declares or references are written, so diagnostics point at a
    name without searching the source. Keyed by role: `name`, a field (`bind`, `target`), a
    field and index (`values.1`, `sources.0`), `given.VAR`, or `kw.WORD` for a clause keyword.
    Positional like `span`: comparison by meaning (ir_schema.compare) drops it."""

    spans: dict[str, Span] = Field(default_factory=dict)


class Provenance(_Named):
    """ℓ(i) = (manual file, line span, optional quote)."""

    manual: str = Field(description="alias of the manual declared in the device")
    file: str = Field(description="manual path as resolved against the spec file's folder")
    lines: tuple[int, int]
    quote: str | None = None
    span: Span | None = None


class Item(_Named):
    span: Span | None = None
    provenance: Provenance | None = None


# ------------------------------------------------------------------ device vocabulary


class Manual(_Named):
    alias: str
    path: str = Field(description="as written in the spec")
    file: str = Field(description="resolved path")
    span: Span | None = None


class StateVar(Item):
    name: str
    type: Literal["enum", "bool", "number"]
    values: tuple[str, ...] = ()
    unit: str | None = None
    range: tuple[float, float] | None = None
    default: Ref | BoolLit | Quantity | None = None
    unknown_default: bool = Field(
        default=False, description="declared `= unknown`: unknown until the state gives it")


class Geometry(_Model):
    """Layout on the panel; the simulator and the grounding are built from it."""

    at: tuple[float, float] | None = None
    at_unit: str | None = None
    size: tuple[float, float] | None = Field(
        default=None, description="width, height (a single size means a round diameter)"
    )
    size_unit: str | None = None
    shape: str | None = None
    color: str | None = None
    stroke: Quantity | None = None
    travel: Quantity | None = None
    force: Quantity | None = Field(default=None, description="trigger threshold")
    rotation: tuple[float, float] | None = None
    rotation_unit: str | None = None


class PositionAngles(Item):
    """The pointer angle of each named position (absolute, like the manuals' "FWD at 45 deg
    right"), so a numeric rotate means the position it lands on. `tolerance` is the half-width
    of a detent; an angle inside no detent counts as no position (fail-closed)."""

    positions: tuple[str, ...]
    angles: tuple[float, ...] = Field(description="the pointer angle of each of `positions`")
    unit: str | None = None
    tolerance: float = 0.0

    @property
    def pairs(self) -> tuple[tuple[str, float], ...]:
        return tuple(zip(self.positions, self.angles, strict=False))


class Control(Item):
    name: str
    kind: str  # a name in ir_schema.kinds.KINDS, whose row says what the control is (lint: E010)
    positions: tuple[str, ...] = ()
    range: tuple[float, float] | None = None
    unit: str | None = None
    label: str | None = None
    aliases: tuple[str, ...] = ()
    geometry: Geometry = Geometry()
    bind: str | None = Field(default=None, description="state variable the control's setting is")
    lit: Expr | None = Field(default=None, description="LED: lit exactly when this holds")
    shows: str | None = Field(default=None, description="display: the state variable shown")
    readonly: bool = False
    default: str | None = None
    angles: PositionAngles | None = Field(
        default=None, description="positional control: the pointer angle of each position")


# ------------------------------------------------------------------ action model


class ActionCall(Item):
    """One primitive with its arguments: a plan step, a procedure step, a test step."""

    primitive: Literal["move_to", "press", "toggle", "rotate", "verify", "wait"]
    target: str | None = None
    value: Ref | Quantity | None = None
    condition: Expr | None = None
    seconds: Quantity | None = None


class Requirement(Item):
    condition: Expr
    message: str | None = None


class Effect(Item):
    var: str
    op: Literal["=", "+=", "-="]
    value: Operand
    when: Expr | None = None


class ActionRule(Item):
    """What one primitive does on matching controls: preconditions, then simultaneous effects."""

    pattern: Pattern
    requires: tuple[Requirement, ...] = ()
    effects: tuple[Effect, ...] = ()
    only_when: tuple[Requirement, ...] = Field(
        default=(), description="`only when C`: the loader derives one safety clause from each")


class AutoTransition(Item):
    """A condition-triggered change the device makes by itself (CRANKING → RUNNING at rpm > 400)."""

    name: str
    when: Expr
    effects: tuple[Effect, ...] = ()


# ------------------------------------------------------------------ modes and Safety FSMs


class Mode(Item):
    name: str
    predicate: Expr


class FsmTransition(Item):
    sources: tuple[str, ...]
    target: str
    trigger: Pattern | None = Field(default=None, description="None: an automatic transition")
    guard: Expr | None = None


class Fsm(Item):
    name: str
    initial: str | None = None
    transitions: tuple[FsmTransition, ...] = ()


# ------------------------------------------------------------------ T, S, P, G


class Branch(_Model):
    kind: Literal["abort", "goto", "run"]
    step: int | None = None
    procedure: str | None = None


class Guard(_Model):
    condition: Expr
    branch: Branch


class ProcStep(Item):
    """s_i = ⟨pre, action, post, guard, retry⟩, plus `when` for conditional steps."""

    index: int
    action: ActionCall
    when: Expr | None = None
    pre: Expr | None = None
    post: Expr | None = None
    guard: Guard | None = None
    retry: int | None = None
    retry_every: Quantity | None = None


class Procedure(Item):
    name: str
    title: str
    pre: Expr | None = None
    post: Expr | None = None
    pre_span: Span | None = None
    post_span: Span | None = None
    pre_provenance: Provenance | None = None
    post_provenance: Provenance | None = None
    steps: tuple[ProcStep, ...] = ()


class SafetyClause(Item):
    """k_j: trigger(x) ⇒ ¬forbidden(x, a)."""

    name: str
    trigger: Expr
    forbid: tuple[Pattern, ...]
    from_action: bool = Field(
        default=False, description="derived from an action's `only when` (fmt prints it there)")


class Parameter(Item):
    """p_k = ⟨unit, [l, r], tolerance, extraction/verification cue⟩."""

    name: str
    unit: str | None = None
    interval: tuple[float, float]
    nominal: Quantity | None = None
    tolerance: Quantity | None = None
    applies_to: str | None = Field(default=None, description="control or state variable")
    cue: str | None = None


SPATIAL_RELATIONS: tuple[str, ...] = ("left_of", "right_of", "above", "below", "near")
AFFILIATION_RELATIONS: tuple[str, ...] = ("part_of", "indicates", "affiliated_with", "groups")
DEPENDENCY_RELATIONS: tuple[str, ...] = (
    "uses", "constrains", "requires", "enables", "inhibits", "monitors", "sets",
)
RELATIONS: tuple[str, ...] = SPATIAL_RELATIONS + AFFILIATION_RELATIONS + DEPENDENCY_RELATIONS


class Relation(Item):
    source: str
    relation: str
    target: str


RuleTemplate = Literal["ltl", "invariant", "forbid", "precedence", "precedence_first", "response",
                       "response_within", "next", "absence"]


class Rule(Item):
    """A temporal rule: the template as written with its arguments, and the LTLf formula it
    means (for `ltl`, the formula as written), a tree over typed atoms built by the parser."""

    name: str
    template: RuleTemplate
    formula: Formula
    args: tuple[Expr, ...] = ()
    within: Quantity | None = Field(
        default=None, description="response_within: the most waiting time from a trigger to its "
        "response; `formula` is the untimed G(a -> F b)")


# ------------------------------------------------------------------ tests inside specs


class ExpectedViolation(Item):
    rule: str
    step: int


class SpecTest(Item):
    name: str
    given: dict[str, Ref | BoolLit | Quantity] = {}
    steps: tuple[ActionCall, ...] = ()
    run: str | None = Field(default=None, description="procedure to run instead of steps")
    expect: Literal["accepted", "rejected"] = "accepted"
    expected: tuple[ExpectedViolation, ...] = ()


class Waiver(Item):
    """`waive @m:L "quote" because "reason"`: one manual statement that no item needs to
    cite, and why; `lint --audit` counts it as justified (docs/spec-language.md)."""

    reason: str


# ------------------------------------------------------------------ device and spec


class Device(Item):
    name: str
    title: str | None = None
    files: tuple[str, ...] = ()
    manuals: tuple[Manual, ...] = ()
    states: tuple[StateVar, ...] = ()
    controls: tuple[Control, ...] = ()
    actions: tuple[ActionRule, ...] = ()
    autos: tuple[AutoTransition, ...] = ()
    modes: tuple[Mode, ...] = ()
    fsms: tuple[Fsm, ...] = ()
    procedures: tuple[Procedure, ...] = ()
    safety: tuple[SafetyClause, ...] = ()
    parameters: tuple[Parameter, ...] = ()
    relations: tuple[Relation, ...] = ()
    rules: tuple[Rule, ...] = ()
    tests: tuple[SpecTest, ...] = ()
    waivers: tuple[Waiver, ...] = ()

    def state(self, name: str) -> StateVar | None:
        return next((s for s in self.states if s.name == name), None)

    def control(self, name: str) -> Control | None:
        return next((c for c in self.controls if c.name == name), None)

    def summary(self) -> dict[str, int]:
        """|T|, |S|, |P|, |G| and the other counts the inventory prints."""
        return {
            "T": len(self.procedures),
            "S": len(self.safety),
            "P": len(self.parameters),
            "G": len(self.relations),
            "rules": len(self.rules),
            "modes": len(self.modes),
            "fsm_transitions": sum(len(f.transitions) for f in self.fsms),
            "controls": len(self.controls),
            "states": len(self.states),
            "actions": len(self.actions),
            "tests": len(self.tests),
        }


class Spec(_Model):
    """Everything loaded from a set of spec files: one or more devices."""

    devices: tuple[Device, ...] = ()

    def device(self, name: str) -> Device | None:
        return next((d for d in self.devices if d.name == name), None)
