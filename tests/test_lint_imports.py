"""`lint` stays light: it never imports torch, mujoco, open3d or hypothesis (the fuzz verb's
alone), and the clean example (enum-only modes) needs no z3."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).parent / "specs" / "example.maco"
HEAVY = ("torch", "mujoco", "open3d", "hypothesis")

PROBE = """
import json, sys
from macoplanner.cli import main
rc = main(["lint", {path!r}, "--no-semantic", "--summary"])
print(json.dumps({{"rc": rc, "modules": sorted(sys.modules)}}))
"""


def _lint_modules(path: Path) -> dict:
    out = subprocess.run([sys.executable, "-c", PROBE.format(path=str(path))],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.splitlines()[-1])


def test_lint_imports_nothing_heavy() -> None:
    got = _lint_modules(EXAMPLE)
    assert got["rc"] == 0
    heavy = [m for m in got["modules"] if m.split(".")[0] in HEAVY]
    assert heavy == []
    assert "z3" not in got["modules"]


def test_importtime_of_lint_help() -> None:
    """`python -X importtime` lists every module `lint --help` loads."""
    code = "import sys; from macoplanner.cli import main; sys.exit(main(['lint', '--help']))"
    res = subprocess.run([sys.executable, "-X", "importtime", "-c", code], capture_output=True,
                         text=True)
    assert res.returncode == 0
    loaded = {line.split("|")[-1].strip() for line in res.stderr.splitlines()
              if line.startswith("import time:")}
    assert "macoplanner.cli" in loaded
    assert not {m for m in loaded if m.split(".")[0] in HEAVY}
