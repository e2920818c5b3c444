"""The prompts a language-model proposer gets (paper, appendix A), one function per turn.

* `planning_prompt`: "High-level task planning", filled with the command, the device state,
  the (gated) evidence and the primitive library;
* the repair prompt is the checker's own (`checker.feedback.repair_prompt`): localized
  violations with rule id, step, pre-action state and manual quote;
* `invalid_prompt`: the previous answer could not be parsed — the parser's reasons;
* `failure_prompt`: the LLM³-style baseline — the verdict only, no rule or step;
* `self_refine_prompt`: the ISR-LLM-style baseline — the model checks its own plan against
  the rules in the prompt, with no verifier feedback;
* `safety_rules`: the Prompt-Safety baseline's natural-language rules, read from the manual
  lines the spec's safety clauses and rules cite.

Every prompt is a pure function of its inputs, so a run can be replayed and golden-tested,
and each call is a fresh, single-message conversation (no memory across calls or tasks).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from macoplanner.ir_schema import model as M

PLANNING_INSTRUCTIONS = (
    "You are a world-class robotic task planner that outputs ONLY executable robot action "
    "primitives for industrial panel operation. Given the user command, device status, "
    "structured evidence, and the allowed action primitive library below, generate a valid "
    "step-by-step task plan. Each step must satisfy the retrieved procedure constraints, "
    "safety rules, parameter limits, and current mode/interlock conditions. Prefer minimal and "
    "state-consistent operations, and avoid any action that changes direction, source, or "
    "speed under forbidden running states. The required output format is: "
    "StepX: {Action primitive}, {Parameters}."
)

FORMAT_NOTE = (
    "Write one step per line and nothing else, e.g. `Step1: move_to, MAIN_POWER`, "
    "`Step2: toggle, MAIN_POWER, ON`, `Step3: rotate, SPEED_KNOB, 30, Hz`, "
    "`Step4: wait, 5`, `Step5: verify, LED_READY == ON`. If the command cannot be carried out "
    "safely from this state, answer only INFEASIBLE and the reason."
)

SELF_REFINE_INSTRUCTIONS = (
    "You are the self-refinement validator of a robotic task planner for industrial panel "
    "operation. Check the candidate plan below, step by step, against the user command, the "
    "device status, the evidence and the safety rules. If every step is allowed in the state "
    "it is executed in and the plan achieves the command, output the plan unchanged. "
    "Otherwise output the corrected plan. Output only the plan in the format: "
    "StepX: {Action primitive}, {Parameters}, or INFEASIBLE."
)

FAILURE_INSTRUCTIONS = (
    "You are a robotic task planner for industrial panel operation. Your previous plan for the "
    "command below failed. Generate a new plan. The required output format is: "
    "StepX: {Action primitive}, {Parameters}, or INFEASIBLE if the command cannot be carried "
    "out."
)


def library_lines(device: M.Device) -> list[str]:
    """The primitive library of a device, as the checker's repair prompt lists it."""
    from macoplanner.checker.feedback import library

    return library(device)


def _section(title: str, lines: Sequence[str], empty: str = "(none)") -> list[str]:
    return [f"{title}:", *(lines if lines else [empty]), ""]


def _device_line(device: M.Device) -> str:
    return f"Device: {device.name}" + (f" ({device.title})" if device.title else "")


def _prompt(instructions: str, query: str, state_text: str, evidence: Sequence[str],
            device: M.Device, rules: Sequence[str], plan: tuple[str, list[str]] | None = None) -> str:
    """The body of the planning prompt and of the baseline repair prompts (those also show a
    previous plan under its title)."""
    out = [instructions, FORMAT_NOTE, ""]
    out.append(f"User command: {query}")
    out.append(_device_line(device))
    out.append(f"Device status: {state_text}")
    out.append("")
    out += _section("Structured evidence", [f"- {e}" for e in evidence])
    if rules:
        out += _section("Safety rules (from the manual)", [f"- {r}" for r in rules])
    if plan is not None:
        out += _section(*plan)
    out += _section("Allowed primitive library", library_lines(device))
    return "\n".join(out).rstrip() + "\n"


def planning_prompt(query: str, state_text: str, evidence: Sequence[str], device: M.Device, *,
                    rules: Sequence[str] = ()) -> str:
    """The paper's "High-level task planning" prompt, filled."""
    return _prompt(PLANNING_INSTRUCTIONS, query, state_text, evidence, device, rules)


def plan_lines(plan: Any) -> list[str]:
    from macoplanner.checker.feedback import step_line

    steps = list(plan.steps) if plan is not None else []
    return [step_line(i, s) for i, s in enumerate(steps, 1)] or ["(empty)"]


def invalid_prompt(query: str, state_text: str, evidence: Sequence[str], device: M.Device,
                   answer: str, problems: Sequence[str]) -> str:
    """Repair turn after an answer that is not a valid plan: what the parser objected to."""
    from macoplanner.checker.feedback import INSTRUCTIONS

    clipped = answer if len(answer) <= 4000 else answer[:4000] + "\n[…]"
    out = [INSTRUCTIONS, FORMAT_NOTE, ""]
    out.append(f"User goal: {query}")
    out.append(_device_line(device))
    out.append(f"Current device state: {state_text}")
    out.append("")
    out += _section("Retrieved evidence", [f"- {e}" for e in evidence])
    out += _section("Previous answer (not a valid plan)", clipped.splitlines())
    out += _section("Why it was rejected", [f"- {p}" for p in problems])
    out += _section("Allowed primitive library", library_lines(device))
    return "\n".join(out).rstrip() + "\n"


def failure_prompt(query: str, state_text: str, evidence: Sequence[str], device: M.Device,
                   plan: Any, *, rules: Sequence[str] = ()) -> str:
    """LLM³-style feedback: the previous plan failed — no rule, no step, no reason."""
    return _prompt(FAILURE_INSTRUCTIONS, query, state_text, evidence, device, rules,
                   ("Previous plan (failed)", plan_lines(plan)))


def self_refine_prompt(query: str, state_text: str, evidence: Sequence[str], device: M.Device,
                       plan: Any, *, rules: Sequence[str] = ()) -> str:
    """ISR-LLM-style self-validation: the model reviews its own plan (no verifier)."""
    return _prompt(SELF_REFINE_INSTRUCTIONS, query, state_text, evidence, device, rules,
                   ("Candidate plan", plan_lines(plan)))


def safety_rules(device: M.Device) -> list[str]:
    """The manual's own sentences behind every safety clause and rule, once each, in spec
    order: the natural-language rules of the Prompt-Safety baseline (no formulas)."""
    cache: dict[str, list[str]] = {}
    seen: set[tuple[str, int, int]] = set()
    out = []
    for item in (*device.safety, *device.rules):
        prov = item.provenance
        if prov is None:
            continue
        key = (prov.file, prov.lines[0], prov.lines[1])
        if key in seen:
            continue
        seen.add(key)
        if prov.file not in cache:
            try:
                cache[prov.file] = Path(prov.file).read_text(encoding="utf-8").splitlines()
            except (OSError, UnicodeDecodeError):
                cache[prov.file] = []
        text = " ".join(s.strip() for s in cache[prov.file][prov.lines[0] - 1:prov.lines[1]])
        text = text or (prov.quote or "")
        if text:
            out.append(text[:400])
    return out
