"""`macoplanner test PATH... [--format human|json] [--coverage-threshold N]`.

Runs the tests written inside spec files (see `testrun`) and prints pass/fail per test and
rule coverage per device. Exit 0: every test passes (and coverage reaches the threshold);
1: a test fails or a device's coverage is below the threshold; 2: the specs cannot be
loaded or a test cannot run (it names unknown things); 3: internal error. Only argparse and
the shared verb layer are imported at module level.
"""

from __future__ import annotations

import argparse
from typing import Any

from macoplanner.cli.common import ExitCode, add_format, compiled_devices


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("paths", nargs="+", metavar="PATH", help="spec files or folders")
    add_format(p)
    p.add_argument("--coverage-threshold", type=float, default=None, metavar="N",
                   help="exit 1 if a device's rule coverage is below N percent")
    p.add_argument("--device", metavar="NAME", action="append",
                   help="only the tests of this device (repeatable)")


def run(args: argparse.Namespace) -> int:
    import sys

    from macoplanner.checker.testrun import run_device
    from macoplanner.compiler.semantics.linked import LinkedDevice
    from macoplanner.grammar.diagnostics import json_text

    runs = [run_device(LinkedDevice(cd), device)
            for device, cd in compiled_devices(args.paths, args.device)]
    threshold = args.coverage_threshold
    if args.format == "json":
        sys.stdout.write(json_text(_json(runs, threshold)))
    else:
        sys.stdout.write(_human(runs, threshold))
    outcomes = [o for r in runs for o in r.outcomes]
    if any(o.error for o in outcomes):  # a test that cannot run: the spec's input is unusable
        return ExitCode.INPUT
    if any(not o.passed for o in outcomes):
        return ExitCode.NO
    if threshold is not None and any(r.coverage < threshold for r in runs):
        return ExitCode.NO
    return ExitCode.OK


def _fmt_finding(f: Any) -> str:
    return f"{f.kind} {f.rule} at {f.step}: {f.message}"


def _human(runs: list[Any], threshold: float | None) -> str:
    out: list[str] = []
    for r in runs:
        passed = sum(o.passed for o in r.outcomes)
        failed = len(r.outcomes) - passed
        out.append(f"{r.device}: {len(r.outcomes)} tests, {passed} passed, {failed} failed")
        for o in r.outcomes:
            if o.error:
                out.append(f"  ERROR {o.name}: {o.error}")
                continue
            out.append(f"  {'PASS' if o.passed else 'FAIL'} {o.name}"
                       + ("" if o.passed else f": expected {o.expect}, got {o.verdict}"))
            for rule, step in o.missing:
                out.append(f"       missing: {rule} at {step}")
            for p in o.problems:
                out.append(f"       procedure: {p}")
            label = "reported" if o.expect == "accepted" else "also reported"
            for f in o.extra:
                out.append(f"       {label}: {_fmt_finding(f)}")
        line = (f"  coverage: {len(r.covered)}/{len(r.rules)} rules ({r.coverage:.1f}%)")
        missing = [x for x in r.rules if x not in r.covered]
        if missing:
            line += f"; not exercised: {', '.join(missing)}"
        if threshold is not None and r.coverage < threshold:
            line += f"  [below the threshold of {threshold:g}%]"
        out.append(line)
    total = [o for r in runs for o in r.outcomes]
    ok = sum(o.passed for o in total)
    out.append(f"{len(total)} tests: {ok} passed, {len(total) - ok} failed")
    return "\n".join(out) + "\n"


def _json(runs: list[Any], threshold: float | None) -> dict[str, Any]:
    def finding(f: Any) -> dict[str, Any]:
        return {"kind": f.kind, "rule": f.rule, "step": f.step, "message": f.message}

    devices = []
    for r in runs:
        devices.append({
            "device": r.device,
            "tests": [{
                "name": o.name, "expect": o.expect, "verdict": o.verdict, "passed": o.passed,
                "error": o.error, "plan": o.actions,
                "missing": [{"rule": a, "step": b} for a, b in o.missing],
                "extra": [finding(f) for f in o.extra],
                "violations": [finding(f) for f in o.findings],
                "procedure_problems": o.problems,
            } for o in r.outcomes],
            "coverage": {"rules": r.rules, "covered": r.covered,
                         "percent": round(r.coverage, 1),
                         "below_threshold": threshold is not None and r.coverage < threshold},
        })
    total = [o for r in runs for o in r.outcomes]
    return {"devices": devices, "passed": sum(o.passed for o in total),
            "failed": sum(not o.passed for o in total)}
