"""What the semantic checks of one device share: the IR, the checker's compiled model, the
rule DFAs, the typed state space and the letter constraint (built on first use).

The verifier itself lives a layer above (`checker`); the lint verb hands it in as `verify`, so
the replay checks (E061, E065) judge plans exactly as `check` would without this layer
importing the one above it."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any, Protocol

from macoplanner.compiler.lint.context import Lint
from macoplanner.compiler.lint.source import Where
from macoplanner.compiler.ltlf import DFA
from macoplanner.compiler.semantics.abstraction import Abstract
from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.findings import Finding
from macoplanner.compiler.semantics.linked import LinkedDevice
from macoplanner.compiler.semantics.patterns import Action
from macoplanner.ir_schema import ltlf as ast
from macoplanner.ir_schema import model as M


class Verdict(Protocol):
    accepted: bool
    findings: list[Finding]


class Verifier(Protocol):
    """`checker.verify.check`: a plan from a start state → its verdict."""

    def __call__(self, linked: LinkedDevice, actions: list[Action],
                 x0: Abstract | list[Any]) -> Verdict: ...


@dataclass
class DeviceContext:
    device: M.Device
    cd: CompiledDevice
    lint: Lint
    verify: Verifier
    linked: LinkedDevice = field(init=False)
    formulas: dict[str, ast.Formula] = field(default_factory=dict)
    dfas: dict[str, DFA] = field(default_factory=dict)

    def __post_init__(self) -> None:
        from macoplanner.compiler.ltlf import compile_dfa

        self.linked = LinkedDevice(self.cd)
        compiled = {r.name for r in self.cd.rules}
        for r in self.device.rules:
            if r.name in compiled:
                self.formulas[r.name] = r.formula
                self.dfas[r.name] = compile_dfa(r.formula)  # cached by formula in the engine

    @functools.cached_property
    def space(self) -> Any:
        from macoplanner.compiler.lint.semantic_z3 import StateSpace

        return StateSpace(self.cd.symbols)

    @functools.cached_property
    def letters(self) -> Any:
        from macoplanner.compiler.lint.semantic_letters import build

        return build(self.cd, self.space)

    def device_name(self) -> Where | Any:
        """The device's name in its first `device NAME {` line."""
        return self.lint.at(self.device, "name")

    def where_text(self, item: M.Item) -> str:
        s = item.span
        return f"{s.file}:{s.line}" if s is not None else "?"
