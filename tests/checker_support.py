"""Helpers shared by the checker tests: fixture devices compiled once per session."""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from macoplanner.checker.verify import CheckResult, Verifier
from macoplanner.compiler.semantics.compiled import CompiledDevice, compile_device
from macoplanner.grammar.loader import load_spec
from macoplanner.ir_schema import model as M

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "specs" / "checker"
SHIPPED = ROOT / "specs"


@functools.cache
def ir(name: str, folder: Path = FIXTURES) -> M.Device:
    res = load_spec([str(folder / f"{name}.maco")])
    assert res.ok, [str(d) for d in res.diagnostics]
    device = res.spec.device(name)
    assert device is not None
    return device


@functools.cache
def compiled(name: str, folder: Path = FIXTURES) -> CompiledDevice:
    return compile_device(ir(name, folder))


def verifier(name: str, folder: Path = FIXTURES) -> Verifier:
    """A fresh verifier (its caches start empty) on a compiled device."""
    return Verifier(compiled(name, folder))


def step(action: str, target: str | None = None, value: Any = None, **kw: Any) -> dict[str, Any]:
    d: dict[str, Any] = {"action": action}
    if target is not None:
        d["target"] = target
    if value is not None:
        d["value"] = value
    d.update(kw)
    return d


def run(name: str, steps: list[dict[str, Any]], initial: dict[str, Any] | None = None,
        state: Any = None, folder: Path = FIXTURES, now: float | None = None) -> CheckResult:
    plan = {"device": name, "initial_state": initial or {}, "steps": steps}
    return verifier(name, folder).run(plan, state, now=now)


def rules_at(result: CheckResult) -> set[tuple[str, str, int]]:
    return {(f.kind, f.rule, f.step) for f in result.findings}


def compile_text(tmp: Path, text: str, name: str = "toy") -> CompiledDevice:
    """Compile a spec written inline in a test (a manual file is created for provenance)."""
    (tmp / "toy.md").write_text("line one\nline two\nline three\n", encoding="utf-8")
    f = tmp / f"{name}.maco"
    f.write_text(text, encoding="utf-8")
    res = load_spec([str(f)])
    assert res.ok, [str(d) for d in res.diagnostics]
    device = res.spec.device(name)
    assert device is not None
    return compile_device(device)


def run_compiled(cd: CompiledDevice, steps: list[dict[str, Any]],
                 initial: dict[str, Any] | None = None, state: Any = None) -> CheckResult:
    plan = {"device": cd.name, "initial_state": initial or {}, "steps": steps}
    return Verifier(cd).run(plan, state)
