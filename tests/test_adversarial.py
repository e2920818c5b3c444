"""The adversarial corpus (tests/adversarial/): plans written from the manuals, judged by `check`.

Each corpus file carries its expected verdict, taken from the manual and not from the specs, so
the corpus is the yardstick of the specs and the semantics. A file with an `expect` block is
well-formed JSON: the block is stripped and the rest is checked as a plan. A file named in its
folder's `expect.json` is deliberately malformed (NaN, duplicate keys, ...) and is checked byte
for byte. "unusable" means exit 2 of `check`; nothing else is a verdict.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from macoplanner.cli import main

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT / "tests" / "adversarial"
SPECS = ROOT / "specs"
EXIT = {"accepted": 0, "rejected": 1, "unusable": 2}

def _cases() -> list[tuple[Path, dict[str, Any] | None]]:
    """Every corpus file with its sidecar expectation (None: the file carries its own)."""
    cases: list[tuple[Path, dict[str, Any] | None]] = []
    for device in sorted(p for p in CORPUS.iterdir() if p.is_dir()):
        sidecar_path = device / "expect.json"
        sidecar = json.loads(sidecar_path.read_text()) if sidecar_path.exists() else {}
        for f in sorted(device.glob("*.json")):
            if f.name != "expect.json":
                cases.append((f, sidecar.get(f.name)))
    return cases


def _id(path: Path) -> str:
    return f"{path.parent.name}/{path.stem}"


def _params() -> list[Any]:
    return [pytest.param(f, e, id=_id(f)) for f, e in _cases()]


def _plan_file(path: Path, sidecar: dict[str, Any] | None, tmp: Path) -> tuple[Path, dict[str, Any]]:
    """The file `check` reads and the expectation; a malformed file is passed as it is."""
    if sidecar is not None:
        return path, sidecar
    doc = json.loads(path.read_text())
    expect = doc.pop("expect")
    plan = tmp / path.name
    plan.write_text(json.dumps(doc))
    return plan, expect


def judge(path: Path, sidecar: dict[str, Any] | None, tmp: Path,
          capsys: pytest.CaptureFixture[str]) -> tuple[str, str, int]:
    """(expected verdict, verdict of `check`, number of violations reported)."""
    plan, expect = _plan_file(path, sidecar, tmp)
    rc = main(["check", str(plan), "--specs", str(SPECS), "--format", "json"])
    out = capsys.readouterr().out
    got = {v: k for k, v in EXIT.items()}.get(rc, f"exit {rc}")
    violations = len(json.loads(out)["violations"]) if rc in (0, 1) else 0
    return expect["verdict"], got, violations


def test_corpus_is_complete() -> None:
    """At least 25 refused and 8 allowed plans per device, each expectation well formed."""
    for device in ("engine", "generator", "laser", "motor_drive"):
        counts = {"accepted": 0, "rejected": 0, "unusable": 0}
        for f, sidecar in _cases():
            if f.parent.name != device:
                continue
            expect = sidecar if sidecar is not None else json.loads(f.read_text())["expect"]
            assert set(expect) == {"verdict", "class", "manual", "why"}, f
            assert 1 <= expect["class"] <= 8, f
            manual, _, line = expect["manual"].partition(":")
            assert manual == f"manuals/{device}.md" and line.isdigit(), f
            assert int(line) <= len((ROOT / manual).read_text().splitlines()), f
            counts[expect["verdict"]] += 1
        assert counts["rejected"] >= 25 and counts["accepted"] >= 8, (device, counts)


@pytest.mark.parametrize(("path", "sidecar"), _params())
def test_adversarial(path: Path, sidecar: dict[str, Any] | None, tmp_path: Path,
                     capsys: pytest.CaptureFixture[str]) -> None:
    expected, got, violations = judge(path, sidecar, tmp_path, capsys)
    assert got == expected
    if expected == "rejected":
        assert violations >= 1
