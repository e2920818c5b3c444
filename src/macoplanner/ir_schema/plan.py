"""The outside documents (docs/formats.md): plan.json, task.json, state documents, check reports.

These models are strict (`extra="forbid"`): an unknown key is a schema error (exit 2), never
silently ignored. Names inside them (devices, controls, state variables) are resolved against
the IR by the checker, which knows the device.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Scalar = str | float | bool
Confidence = Annotated[float, Field(ge=0.0, le=1.0)]


class _Doc(BaseModel):
    # strict: "5" is not a number and true is not 1 second; NaN and infinities are not numbers
    # of any reading or plan (a NaN compares false with everything, so it would pass a check
    # that should fail); the JSON Schemas say the same.
    model_config = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False)


class PlanStep(_Doc):
    """One primitive: move_to(target), press(target), toggle(target, value),
    rotate(target, value[, unit]), verify(condition), wait(seconds)."""

    action: Literal["move_to", "press", "toggle", "rotate", "verify", "wait"]
    target: str | None = None
    value: str | float | None = None
    unit: str | None = None
    condition: str | None = None
    seconds: float | None = None

    @model_validator(mode="after")
    def _arguments_fit_the_primitive(self) -> PlanStep:
        needs = {
            "move_to": {"target"},
            "press": {"target"},
            "toggle": {"target", "value"},
            "rotate": {"target", "value"},
            "verify": {"condition"},
            "wait": {"seconds"},
        }[self.action]
        allowed = needs | ({"unit"} if self.action == "rotate" else set())
        given = {k for k in ("target", "value", "unit", "condition", "seconds")
                 if getattr(self, k) is not None}
        if missing := needs - given:
            raise ValueError(f"{self.action} needs {', '.join(sorted(missing))}")
        if extra := given - allowed:
            raise ValueError(f"{self.action} takes no {', '.join(sorted(extra))}")
        if self.action == "toggle" and not isinstance(self.value, str):
            raise ValueError("toggle needs a named position as value")
        if self.seconds is not None and self.seconds < 0:
            raise ValueError("wait needs a non-negative number of seconds")
        return self


class Plan(_Doc):
    device: str
    initial_state: dict[str, Scalar] = {}
    steps: list[PlanStep]


class Task(_Doc):
    device: str
    initial_state: dict[str, Scalar] = {}
    goal: dict[str, Scalar] | str = Field(
        description="conjunction of variable: value, or a condition in the spec's syntax"
    )


class DeviceState(_Doc):
    """A flat state document: state variable (or control) -> value; null = unknown."""

    state: dict[str, Scalar | None]


class DeviceMemory(_Doc):
    """The paper's device-memory slots, marked by `format` so that it is never guessed from
    other key names. Per-slot confidence/timestamp may be maps keyed by the control or
    parameter name; values older than 5 s, or below the confidence floor, are stale and become
    unknown in Abs()."""

    format: Literal["device-memory"] = Field(
        description="required marker: this document is device memory, not a flat state")
    device: str | None = None
    mode: str | None = None
    control_states: dict[str, Scalar | None] = {}
    parameters: dict[str, Scalar | None] = {}
    last_action: str | None = None
    verification_status: dict[str, bool] | Literal["verified", "failed"] | None = Field(
        default=None, description="per reading (false = failed), or for every reading")
    confidence: Confidence | dict[str, Confidence] = 1.0
    timestamp: float | dict[str, float] | None = None
    now: float | None = Field(default=None, description="reference time for staleness; "
                              "required with timestamp unless the verb is given --now")


class _Report(BaseModel):
    """Output documents: read back from JSON (lists for tuples), so not strict."""

    model_config = ConfigDict(frozen=True, extra="forbid")


class Source(_Report):
    file: str
    lines: tuple[int, int]
    quote: str | None = None


ViolationKind = Literal["ltl", "safety", "fsm", "precondition", "parameter", "verify"]


class Violation(_Report):
    kind: ViolationKind
    rule: str
    step: int = Field(description="1-based index of the offending step")
    message: str
    state_before: dict[str, Scalar | None] = {}
    formula: str | None = None
    source: Source | None = None


class CheckReport(_Report):
    verdict: Literal["accepted", "rejected"]
    device: str
    violations: list[Violation] = []
