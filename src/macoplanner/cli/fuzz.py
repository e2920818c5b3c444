"""`macoplanner fuzz --specs DIR [--device NAME] [--examples N] [--seed S] [-o OUTDIR]
[--format human|json]`: differential fuzzing of the verifier against the reference semantics.

For each device, hypothesis draws N plans (`checker.fuzz_strategies`: the manual's procedures
from their test and precondition states, then mutations), which are checked by the optimized
verifier and by the independent reference verifier (`reference`), and the optimized
verifier's prefix-closure, earliest-step minimality, unit-renaming invariance and detent-angle
invariance are checked on the way (`fuzz_check`); the report says how many plans each
mutation (angle forms, emergency-only steps, safety facts, timer boundaries) changed. Every
failure is counted and shrunk by hypothesis to a minimal plan (`checker.fuzz_run`); each distinct minimal plan (up to `MAX_KEPT` per device and check) is
written to OUTDIR as `<device>-<n>.plan.json` (a plan `macoplanner check` accepts as input)
with `<device>-<n>.json` beside it (what differed, and the plan before shrinking). The same
seed gives the same plans.

Exit 0: no failure; 1: failures (written to OUTDIR); 2: the specs cannot be used or a device
is unknown; 3: internal error. Only argparse and the shared verb layer are imported at module
level.
"""

from __future__ import annotations

import argparse
from typing import Any

from macoplanner.cli.common import ExitCode, UsageError, add_format, compiled_devices


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--specs", required=True, metavar="DIR", action="append",
                   help="spec folder or file (repeatable)")
    p.add_argument("--device", metavar="NAME", action="append",
                   help="fuzz only this device (repeatable; default: every device)")
    p.add_argument("--examples", type=int, default=1000, metavar="N",
                   help="plans per device (default: 1000)")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="random seed; the same seed gives the same plans (default: 0)")
    p.add_argument("-o", "--output", default="fuzz-failures", metavar="OUTDIR",
                   help="folder for the minimal failing plans (default: fuzz-failures)")
    add_format(p)


def run(args: argparse.Namespace) -> int:
    import sys
    import time

    from macoplanner.checker.fuzz_run import fuzz_device
    from macoplanner.grammar.diagnostics import json_text

    if args.examples < 0:
        raise UsageError("--examples must be 0 or more")
    reports = []
    for device, cd in compiled_devices(args.specs, args.device):
        start = time.perf_counter()
        rep = fuzz_device(device, cd, args.examples, args.seed)
        rep["seconds"] = round(time.perf_counter() - start, 2)
        reports.append(rep)
    written = _write(reports, args.output)
    if args.format == "json":
        doc = {"seed": args.seed, "examples": args.examples, "devices": reports,
               "failures": sum(r["failures"] for r in reports), "written": written}
        for r in doc["devices"]:
            r.pop("kept", None)
        sys.stdout.write(json_text(doc))
    else:
        sys.stdout.write(_human(reports, written))
    return ExitCode.NO if any(r["failures"] for r in reports) else ExitCode.OK


def _write(reports: list[dict[str, Any]], folder: str) -> list[str]:
    from pathlib import Path

    from macoplanner.grammar.diagnostics import json_text

    written: list[str] = []
    if not any(r["kept"] for r in reports):
        return written
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    for r in reports:
        for i, k in enumerate(r["kept"], 1):
            stem = f"{r['device']}-{i:03d}"
            (out / f"{stem}.plan.json").write_text(json_text(k["plan"]), encoding="utf-8")
            info = {"device": r["device"], "check": k["check"], "message": k["message"],
                    **k["details"], "original_plan": k["original_plan"]}
            (out / f"{stem}.json").write_text(json_text(info), encoding="utf-8")
            written.append(str(out / f"{stem}.plan.json"))
    return written


def _human(reports: list[dict[str, Any]], written: list[str]) -> str:
    from macoplanner.checker.fuzz_run import MAX_KEPT

    lines = []
    for r in reports:
        checks = ", ".join(f"{k} {r['checks'][k] - r['failed'][k]}/{r['checks'][k]}"
                           for k in r["checks"])
        lines.append(f"{r['device']}: {r['plans']} plans ({r['accepted']} accepted, "
                     f"{r['rejected']} rejected, {r['input']} refused as input"
                     + (f"; {r['unknown']} outside the reference: a start value unknown"
                        if r.get("unknown") else "") + ") in "
                     f"{r['seconds']:.1f} s; passed: {checks}")
        if r.get("mutations"):
            lines.append("  mutated: " + ", ".join(f"{k} {v}" for k, v in r["mutations"].items()))
        for k in r["kept"]:
            lines.append(f"  FAIL {k['check']}: {k['message']}")
        if r["failures"] > len(r["kept"]):
            lines.append(f"  ({r['failures'] - len(r['kept'])} more failures: repeats of a "
                         "minimal plan above, or past the first "
                         f"{MAX_KEPT} of a check)")
    total = sum(r["failures"] for r in reports)
    lines.append(f"{sum(r['plans'] for r in reports)} plans, {total} failure"
                 f"{'' if total == 1 else 's'}")
    lines.extend(f"  written: {w}" for w in written)
    return "\n".join(lines) + "\n"
