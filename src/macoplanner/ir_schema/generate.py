"""Write the JSON Schemas of the IR and of the outside documents (docs/formats.md).

`python -m macoplanner.ir_schema.generate` rewrites `ir_schema/schemas/*.json` from the
pydantic models; `--check` only compares and exits 1 when a committed schema is stale, so CI
catches a model change that was not followed by a regeneration. Output is deterministic
(sorted keys, two-space indent, trailing newline), so the committed files diff cleanly.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from pydantic import BaseModel

from macoplanner.ir_schema import model as M
from macoplanner.ir_schema import plan as P

SCHEMA_DIR = Path(__file__).with_name("schemas")
DIALECT = "https://json-schema.org/draft/2020-12/schema"

# file stem -> the model it describes
MODELS: dict[str, type[BaseModel]] = {
    "spec": M.Spec,
    "device": M.Device,
    "plan": P.Plan,
    "task": P.Task,
    "device_state": P.DeviceState,
    "device_memory": P.DeviceMemory,
    "check_report": P.CheckReport,
}


def schema_of(model: type[BaseModel]) -> dict[str, object]:
    return {"$schema": DIALECT, **model.model_json_schema(mode="validation")}


def render(model: type[BaseModel]) -> str:
    return json.dumps(schema_of(model), indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def stale(folder: Path = SCHEMA_DIR) -> list[Path]:
    """The schema files that are missing or differ from what the models generate."""
    out = []
    for stem, model in MODELS.items():
        path = folder / f"{stem}.json"
        try:
            current = path.read_text(encoding="utf-8")
        except OSError:
            current = None
        if current != render(model):
            out.append(path)
    return out


def write(folder: Path = SCHEMA_DIR) -> list[Path]:
    """(Re)write every schema that changed; returns those written."""
    folder.mkdir(parents=True, exist_ok=True)
    changed = stale(folder)
    for path in changed:
        path.write_text(render(MODELS[path.stem]), encoding="utf-8")
    return changed


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m macoplanner.ir_schema.generate",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true",
                        help="exit 1 if a committed schema is stale; write nothing")
    parser.add_argument("--out", type=Path, default=SCHEMA_DIR, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.check:
        old = stale(args.out)
        for path in old:
            print(f"stale: {path} (run python -m macoplanner.ir_schema.generate)")
        return 1 if old else 0
    for path in write(args.out):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
