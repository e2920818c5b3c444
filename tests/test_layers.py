"""The package's layers can be drawn: every import, top-level or inside a function, points down.

ir_schema ← grammar ← compiler ← checker ← planner_bridge, sim ← cli. A module imports only
its own layer and those below it; `planner_bridge` and `sim` do not import each other; lark is
imported only in `grammar/`; the reference verifier (`checker/reference/`) imports nothing of
the package but `ir_schema` (and the LTLf reference evaluator it reuses), except for the
spec's parsers in `checker/reference/parsing.py`.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "src" / "macoplanner"
RANK = {"ir_schema": 0, "grammar": 1, "compiler": 2, "checker": 3,
        "planner_bridge": 4, "sim": 4, "cli": 5}


def _module(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, package: str | None = None) -> list[tuple[int, str]]:
    """(line, absolute module) of every import in `path`, relative ones resolved."""
    if package is None:
        package = _module(path) if path.name == "__init__.py" else _module(path).rpartition(".")[0]
    out: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.append((node.lineno, name))
            # `from macoplanner.compiler import lint` names a module, not just a package
            out += [(node.lineno, f"{name}.{a.name}") for a in node.names]
    return out


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "macoplanner" and len(parts) > 1 and parts[1] in RANK else None


SOURCES = sorted(PKG.rglob("*.py"))


def _cases(paths: list[Path]) -> list[object]:
    return [pytest.param(p, id=str(p.relative_to(PKG))) for p in paths]


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_point_down(path: Path) -> None:
    here = _layer(_module(path))
    wrong = []
    for line, target in _imports(path):
        there = _layer(target)
        if here is None or there is None or there == here:
            continue
        if RANK[there] >= RANK[here]:  # above, or beside (planner_bridge and sim)
            wrong.append(f"{path.relative_to(PKG)}:{line} ({here}) imports {target} ({there})")
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("path", _cases(SOURCES))
def test_lark_only_in_grammar(path: Path) -> None:
    if _layer(_module(path)) == "grammar":
        return
    lark = [f"{path.relative_to(PKG)}:{line}" for line, t in _imports(path)
            if t.split(".")[0] == "lark"]
    assert not lark, f"lark is imported outside grammar/: {lark}"


REFERENCE = sorted((PKG / "checker" / "reference").rglob("*.py"))


@pytest.mark.parametrize("path", _cases(REFERENCE))
def test_reference_verifier_is_independent(path: Path) -> None:
    allowed = ("macoplanner.ir_schema", "macoplanner.checker.reference",
               "macoplanner.compiler.ltlf.reference")
    bad = [f"{line}: {t}" for line, t in _imports(path)
           if t.startswith("macoplanner") and not t.startswith(allowed)
           and t not in ("macoplanner", "macoplanner.checker", "macoplanner.compiler.ltlf",
                         "macoplanner.compiler")]
    assert not bad, f"{path.relative_to(PKG)} imports the optimized path: {bad}"


def test_the_scanner_sees_local_and_relative_imports(tmp_path: Path) -> None:
    f = tmp_path / "probe.py"
    f.write_text("def f():\n    from macoplanner.checker.verify import check\n"
                 "    from ..checker import report\n")
    found = {t for _, t in _imports(f, "macoplanner.compiler")}
    assert {"macoplanner.checker.verify", "macoplanner.checker.report"} <= found
