"""Helpers shared by the PDDL tests: spec folders and devices loaded once per session."""

from __future__ import annotations

import functools
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "specs"
PANEL = ROOT / "tests" / "specs" / "pddl"


@functools.cache
def handle(name: str, folder: Path = SPECS):
    from macoplanner.compiler.pddl.loading import load_device

    return load_device(str(folder), name)
