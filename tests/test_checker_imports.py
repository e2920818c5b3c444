"""The check path stays light: registering the verbs imports nothing, and a warm `check`
imports neither pint, z3, networkx, dd, lark nor hypothesis (heavy imports are lazy;
hypothesis is for the fuzz verb alone)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from checker_support import FIXTURES, ROOT

HEAVY = ("pint", "z3", "networkx", "dd", "lark", "torch", "mujoco", "open3d", "hypothesis",
         "macoplanner.grammar.parser", "macoplanner.compiler.ltlf", "macoplanner.ir_schema.model")

PROBE = """
import argparse, json, sys
from macoplanner.cli import check as command
p = argparse.ArgumentParser(); command.add_arguments(p)
rc = command.run(p.parse_args(sys.argv[1:]))
heavy = sorted(m for m in sys.modules if m.split('.')[0] in {heavy_roots!r} or m in {heavy!r})
print(json.dumps({{"rc": rc, "heavy": heavy}}))
"""


def _env(tmp: Path) -> dict[str, str]:
    return {**os.environ, "MACOPLANNER_CACHE_DIR": str(tmp / "cache"),
            "PYTHONPATH": str(ROOT / "src")}


def test_verb_modules_import_nothing_heavy() -> None:
    code = ("import sys; import macoplanner.cli.check, macoplanner.cli.test; "
            "print(sorted(m for m in sys.modules if m.startswith(('pydantic', 'lark', "
            "'hypothesis', 'macoplanner.checker.verify', 'macoplanner.ir_schema'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_warm_check_imports_nothing_heavy(tmp_path: Path) -> None:
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({
        "device": "generator", "initial_state": {"engine": "RUNNING"},
        "steps": [{"action": "move_to", "target": "LED_ON"},
                  {"action": "verify", "condition": "LED_ON == ON"},
                  {"action": "toggle", "target": "FUEL_VALVE", "value": "CLOSED"},
                  {"action": "toggle", "target": "LOAD_SWITCH", "value": "ON"}]}))
    roots = sorted({h for h in HEAVY if "." not in h})
    code = PROBE.format(heavy_roots=set(roots), heavy=[h for h in HEAVY if "." in h])
    args = [sys.executable, "-c", code, str(plan), "--specs", str(FIXTURES)]
    first = subprocess.run(args, env=_env(tmp_path), capture_output=True, text=True)
    # cold: compiles (pint, lark, the LTLf engine) and fills the cache; rejected, as the load
    # needs the AC OK lamp
    assert json.loads(first.stdout.strip().splitlines()[-1])["rc"] == 1, first.stderr
    warm = subprocess.run(args, env=_env(tmp_path), capture_output=True, text=True)
    result = json.loads(warm.stdout.strip().splitlines()[-1])
    assert result == {"rc": 1, "heavy": []}, result


def test_spec_tests_import_no_hypothesis(tmp_path: Path) -> None:
    """`test` runs the spec's own tests; generation and shrinking are the fuzz verb's."""
    code = ("import json, sys; from macoplanner.cli import main; "
            f"rc = main(['test', {str(FIXTURES)!r}]); "
            "print(json.dumps([rc, sorted(m for m in sys.modules if m.startswith('hypothesis'))]))")
    out = subprocess.run([sys.executable, "-c", code], env=_env(tmp_path), capture_output=True,
                         text=True)
    rc, loaded = json.loads(out.stdout.strip().splitlines()[-1])
    assert rc in (0, 1) and loaded == [], out.stderr
