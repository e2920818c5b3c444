"""The control-kind table is the only place that knows kinds.

Every kind the docs name is a row and every row is named there; specs use no other kind; no
module outside the table tests a kind name; the rows keep what the code did before the table;
and each column decides what lint, both verifiers and retrieval do with a control of that kind,
also for kinds that exist only in these tests (so no module can be deciding by name).
"""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path
from types import MappingProxyType

import pytest

from macoplanner.checker.fuzz_check import Checks
from macoplanner.cli import main
from macoplanner.compiler.lint.checks import static_checks
from macoplanner.compiler.semantics.compiled import compile_device
from macoplanner.grammar.loader import load_spec
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.plan import Plan
from macoplanner.planner_bridge.retrieval.decompose import decompose

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "src" / "macoplanner"
TABLE = PKG / "ir_schema" / "kinds.py"
NAMES = sorted(K.KINDS)


def _kind(name: str, actions: tuple[K.Operation, ...] = (), **columns: object) -> K.ControlKind:
    row = {"setting": None, "ranged": False, "lamp": False, "shows": None, "dial": False}
    return K.ControlKind(name=name, noun=name, plural=name + "s", actions=frozenset(actions),
                         **{**row, **columns})  # type: ignore[arg-type]


# Rows no spec has: each column taken once more, in combinations the real kinds do not have.
HYPOTHETICAL = (
    _kind("rocker", ("toggle",), setting="positions"),
    _kind("slider", ("rotate",), setting="number", ranged=True, dial=True),
    _kind("pushdial", ("press", "rotate"), setting="positions", dial=True),
    _kind("beacon", lamp=True),
    _kind("gauge", ranged=True, shows="required"),
    _kind("probe", shows="allowed"),
)
ALL = NAMES + [k.name for k in HYPOTHETICAL]


@pytest.fixture
def table(monkeypatch: pytest.MonkeyPatch) -> None:
    """The table with the hypothetical kinds added."""
    monkeypatch.setattr(K, "KINDS", MappingProxyType(
        {**K.KINDS, **{k.name: k for k in HYPOTHETICAL}}))


# ------------------------------------------------------------------ (a) one list of kinds


def test_the_docs_name_exactly_the_kinds_of_the_table() -> None:
    text = (ROOT / "docs" / "spec-language.md").read_text()
    m = re.search(r"^Kinds: (.*?)\n\n", text, re.M | re.S)
    assert m, "docs/spec-language.md lists the kinds in a paragraph starting `Kinds:`"
    assert re.findall(r"`([a-z_]+)`", m.group(1)) == list(K.KINDS)


def test_specs_use_only_kinds_of_the_table() -> None:
    files = [*(ROOT / "specs").glob("*.maco"), *(ROOT / "tests/specs/checker").glob("*.maco")]
    used = {k for f in files
            for k in re.findall(r"^\s*control\s+\w+\s*:\s*(\w+)", f.read_text(), re.M)}
    assert used and used <= set(K.KINDS), used - set(K.KINDS)


def test_the_rows_keep_what_each_kind_did_before_the_table() -> None:
    before = {  # actions, setting, numeric range allowed, lamp, shows, dial
        "button": ({"press"}, None, False, False, None, False),
        "switch": ({"toggle"}, "positions", False, False, None, False),
        "selector": ({"toggle", "rotate"}, "positions", False, False, None, True),
        "keyswitch": ({"press", "toggle", "rotate"}, "positions", False, False, None, False),
        "knob": ({"rotate"}, "number", True, False, None, True),
        "led": (set(), None, False, True, None, False),
        "estop": ({"press"}, None, False, False, None, False),
        "display": (set(), None, True, False, "required", False),
        "sensor": (set(), None, True, False, "allowed", False),
    }
    assert {n: (set(k.actions), k.setting, k.ranged, k.lamp, k.shows, k.dial)
            for n, k in K.KINDS.items() if n in before} == before


def test_an_unknown_kind_accepts_and_declares_nothing() -> None:
    k = K.of("slider")
    assert k is K.NO_KIND and k.passive and k.setting is None
    assert not (k.ranged or k.lamp or k.shows or k.dial)


# ------------------------------------------------------------------ (b) nobody else tests names


def _kind_literals(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, name) of kind-name strings used as kind tests: compared, tested for membership,
    collected (tuple, list, set, dict key) or matched."""
    out: list[tuple[int, str]] = []

    def names_in(node: ast.AST) -> None:
        for n in ast.walk(node):
            if isinstance(n, ast.Constant) and n.value in K.KINDS:
                out.append((n.lineno, n.value))

    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            for side in (node.left, *node.comparators):
                names_in(side)
        elif isinstance(node, ast.Dict):
            for key in node.keys:
                if key is not None:
                    names_in(key)
        elif isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            names_in(node)
        elif isinstance(node, ast.MatchValue):
            names_in(node.value)
    return sorted(set(out))


def test_the_scan_sees_kind_tests() -> None:
    code = ('if c.kind == "led": pass\n'
            'ok = kind in ("knob", "selector")\n'
            'FITS = {"press": frozenset({"button"})}\n'
            'RANK = {"estop": 1}\n'
            'msg = f"the {noun} {name}"\n'
            'def f(): """A knob or a led."""\n')
    assert sorted(n for _, n in _kind_literals(ast.parse(code))) == [
        "button", "estop", "knob", "led", "selector"]


@pytest.mark.parametrize("path", sorted(p for p in PKG.rglob("*.py") if p != TABLE),
                         ids=lambda p: str(p.relative_to(PKG)))
def test_no_module_outside_the_table_tests_a_kind_name(path: Path) -> None:
    found = _kind_literals(ast.parse(path.read_text(), str(path)))
    assert not found, f"ask ir_schema.kinds instead of testing {found}"


# ------------------------------------------------------------------ (c) the columns decide


def _decl(k: K.ControlKind, extra: str = "") -> str:
    """A declaration that the row says is complete."""
    domain = {"positions": " {A, B}", "number": " [0, 10] Hz"}.get(k.setting or "", "")
    body = [*(["lit when flag"] if k.lamp else []),
            *(["shows level"] if k.shows == "required" else []), *([extra] if extra else [])]
    return f"  control C_{k.name}: {k.name}{domain}" + (f" {{ {' '.join(body)} }}" if body else "")


def _load(tmp: Path, controls: list[str]) -> tuple[M.Device, list[str]]:
    """The device of a spec with these control lines, and its lint error codes."""
    path = tmp / "kinds_demo.maco"
    path.write_text("device kinds_demo {\n  state flag: bool = false\n"
                    "  state level: number Hz [0, 10] = 0 Hz\n"
                    "  state mode: enum {A, B} = A\n" + "\n".join(controls) + "\n}\n")
    result = load_spec([path])
    assert result.ok, result.diagnostics
    errors = [d.code for d in static_checks(result).diagnostics if d.severity == "error"]
    return result.spec.devices[0], errors


@pytest.mark.usefixtures("table")
def test_every_kind_declared_as_its_row_says_is_lint_clean(tmp_path: Path) -> None:
    _, errors = _load(tmp_path, [_decl(k) for k in K.KINDS.values()])
    assert errors == []


@pytest.mark.usefixtures("table")
@pytest.mark.parametrize("name", ALL)
def test_what_a_declaration_may_say_follows_the_row(name: str, tmp_path: Path) -> None:
    k = K.KINDS[name]
    cases = {  # attribute -> (allowed by the row, extra declaration text)
        "positions": (k.setting == "positions", f"  control X: {name} {{A, B}}"),
        "range": (k.ranged, f"  control X: {name} [0, 10] Hz"),
        "lit": (k.lamp, _decl(k, "lit when flag").replace(f"C_{name}", "X")),
        "shows": (k.shows is not None, _decl(k, "shows level").replace(f"C_{name}", "X")),
        "bind": (k.setting is not None, _decl(k, "bind " + (
            "level" if k.setting == "number" else "mode")).replace(f"C_{name}", "X")),
    }
    for what, (allowed, line) in cases.items():
        _, errors = _load(tmp_path, [line])
        if k.lamp and what != "lit" and "lit when" not in line:
            errors.remove("E019")  # the LED itself says nothing about when it is lit
        if k.shows == "required" and what != "shows" and "shows" not in line:
            errors.remove("E019")
        assert (not errors) == allowed, (what, errors)


@pytest.mark.usefixtures("table")
@pytest.mark.parametrize("name", ALL)
def test_what_a_declaration_must_say_follows_the_row(name: str, tmp_path: Path) -> None:
    k = K.KINDS[name]
    _, errors = _load(tmp_path, [f"  control X: {name}"])
    needs = k.setting is not None or k.lamp or k.shows == "required"
    assert errors == (["E019"] if needs else [])


def _step(k: K.ControlKind, op: str) -> dict[str, object]:
    target = f"C_{k.name}"
    if op == "press":
        return {"action": op, "target": target}
    if k.setting == "number" and op == "rotate":
        return {"action": op, "target": target, "value": 5, "unit": "Hz"}
    return {"action": op, "target": target, "value": "B"}


@pytest.mark.usefixtures("table")
@pytest.mark.parametrize("op", K.OPERATIONS)
def test_both_verifiers_accept_exactly_the_kinds_actions(op: str, tmp_path: Path) -> None:
    device, _ = _load(tmp_path, [_decl(k) for k in K.KINDS.values()])
    checks = Checks(device, compile_device(device))
    for k in K.KINDS.values():
        plan = Plan.model_validate({"device": device.name, "steps": [_step(k, op)]})
        kinds = {checks.optimized(plan).kind, checks.reference(plan)[0].kind}
        assert kinds == ({"result"} if op in k.actions else {"input"}), (k.name, kinds)


@pytest.mark.usefixtures("table")
@pytest.mark.parametrize("name", ALL)
def test_a_rotation_range_makes_every_kind_but_a_passive_one_rotatable(
        name: str, tmp_path: Path) -> None:
    k = K.KINDS[name]
    device, errors = _load(tmp_path, [_decl(k, "rotation 0 .. 90 deg")])
    assert errors == []
    checks = Checks(device, compile_device(device))
    step = {"action": "rotate", "target": f"C_{name}", "value": 45, "unit": "deg"}
    if k.setting is not None:
        step = _step(k, "rotate")
    plan = Plan.model_validate({"device": device.name, "steps": [step]})
    kinds = {checks.optimized(plan).kind, checks.reference(plan)[0].kind}
    assert kinds == ({"input"} if k.passive else {"result"}), kinds


@pytest.mark.usefixtures("table")
def test_check_refuses_to_press_a_passive_control_and_reads_a_lamp(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MACOPLANNER_CACHE_DIR", str(tmp_path / "cache"))
    _load(tmp_path, [_decl(k) for k in K.KINDS.values()])
    lamps = [k.name for k in K.KINDS.values() if k.lamp]
    plans: list[tuple[dict[str, object], int]] = [  # one step, the exit code
        *(({"action": "press", "target": f"C_{k.name}"}, 2)
          for k in K.KINDS.values() if k.passive),
        *(({"action": "verify", "condition": f"C_{n} == OFF"}, 0) for n in lamps),
        *(({"action": "verify", "condition": f"C_{n} == ON"}, 1) for n in lamps)]
    for step, rc in plans:
        plan = tmp_path / "plan.json"
        plan.write_text(json.dumps({"device": "kinds_demo", "steps": [step]}))
        assert main(["check", str(plan), "--specs", str(tmp_path)]) == rc, step
        err = capsys.readouterr().err
        assert rc != 2 or "does not apply" in err, err


@pytest.mark.usefixtures("table")
@pytest.mark.parametrize("name", ALL)
def test_an_instruction_about_a_dial_asks_for_its_parameters(name: str, tmp_path: Path) -> None:
    k = K.KINDS[name]
    device, _ = _load(tmp_path, [_decl(k)])
    demands = decompose(f"set c {name} now", {}, device).demands
    assert bool(demands["param"]) == (k.dial or k.setting == "number"), demands
