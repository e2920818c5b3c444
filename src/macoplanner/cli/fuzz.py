"""`macoplanner fuzz --specs DIR [--device NAME] [--examples N] [--seed S] [-o OUTDIR]
[--format human|json]`: differential fuzzing of the verifier against the reference semantics.

For each device, N plans (`fuzz_gen`: the manual's procedures from their test and
precondition states, then mutations) are checked by the optimized verifier and by the
independent reference verifier (`reference`), and the optimized verifier's prefix-closure,
earliest-step minimality and unit-renaming invariance are checked on the way (`fuzz_check`).
Every failure is counted and shrunk to a minimal plan (delta debugging); each distinct minimal
plan (up to `MAX_KEPT` per device and check) is written to OUTDIR as `<device>-<n>.plan.json`
(a plan `macoplanner check` accepts as input) with `<device>-<n>.json` beside it (what
differed, and the plan before shrinking). The same seed gives the same plans.

Exit 0: no failure; 1: failures (written to OUTDIR); 2: the specs cannot be used or a device
is unknown; 3: internal error. Only argparse and the shared verb layer are imported at module
level.
"""

from __future__ import annotations

import argparse
from typing import Any

from macoplanner.cli.common import ExitCode, UsageError, add_format

#: Failures shrunk and written per device and check; later ones are counted, not written
#: (a badly broken verifier fails on most plans, and each shrink costs hundreds of checks).
MAX_KEPT = 25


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

    from macoplanner.compiler.semantics.cache import UnknownDevice
    from macoplanner.compiler.semantics.compiled import CompileError, compile_device
    from macoplanner.grammar.diagnostics import SpecError, json_text
    from macoplanner.grammar.loader import load_spec

    if args.examples < 0:
        raise UsageError("--examples must be 0 or more")
    result = load_spec(args.specs)
    if not result.ok:
        raise result.error()
    names = [d.name for d in result.spec.devices]
    for n in args.device or ():
        if n not in names:
            raise UnknownDevice(n, names, args.specs)
    reports = []
    for device in result.spec.devices:
        if args.device and device.name not in args.device:
            continue
        try:
            cd = compile_device(device)
        except CompileError as e:
            raise SpecError(e.diagnostics, result.sources()) from None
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


def fuzz_device(device: Any, cd: Any, examples: int, seed: int) -> dict[str, Any]:
    """Fuzz one device; returns its report (failures shrunk, in `kept`)."""
    import random

    from macoplanner.checker.fuzz_check import Checks, sample_tail, shrink
    from macoplanner.checker.fuzz_gen import Generator

    rng = random.Random(f"{seed}:{device.name}")
    gen = Generator(device, cd, rng)
    checks = Checks(device, cd)
    counts = {"plans": 0, "accepted": 0, "rejected": 0, "input": 0, "spec": 0}
    ran = {"differential": 0, "extension": 0, "minimality": 0, "renaming": 0}
    failed = dict.fromkeys(ran, 0)
    shrunk = dict.fromkeys(ran, 0)
    kept: list[dict[str, Any]] = []
    stream = gen.plans()
    for _ in range(examples):
        plan = next(stream)
        counts["plans"] += 1
        found = []
        fail, opt, detail = checks.differential(plan)
        ran["differential"] += 1
        if fail is not None:
            found.append(fail)
        else:
            key = opt.verdict if opt.kind == "result" else opt.kind
            counts[key or "input"] += 1
            if opt.kind == "result":
                renamed = checks.renaming(plan, opt)
                if renamed is not False:
                    ran["renaming"] += 1
                    found.append(renamed)
                if opt.verdict == "rejected":
                    ran["extension"] += 1
                    ran["minimality"] += 1
                    found.append(checks.extension(plan, opt, detail,
                                                  sample_tail(gen.vocabulary, rng)))
                    found.append(checks.minimality(plan, opt, detail))
        for f in found:
            if f is None or f is False:
                continue
            failed[f.check] += 1
            if (sum(1 for k in kept if k["check"] == f.check) >= MAX_KEPT
                    or shrunk[f.check] >= 4 * MAX_KEPT):
                continue
            shrunk[f.check] += 1
            small = shrink(f.plan, f.still_fails)
            if any(k["check"] == f.check and k["plan"] == small for k in kept):
                continue  # the same minimal plan again: one file is enough
            details = _details(checks, f, small)
            message = details.pop("difference", f.message)
            kept.append({"check": f.check, "message": message, "plan": small,
                         "original_plan": f.plan, "details": details})
    return {"device": device.name, **counts, "checks": ran, "failed": failed,
            "failures": sum(failed.values()), "kept": kept}


def _details(checks: Any, f: Any, small: dict[str, Any]) -> dict[str, Any]:
    """The details of a failure, recomputed on the shrunk plan where that is cheap."""
    from macoplanner.checker.fuzz_check import difference

    out = dict(f.details)
    if f.check == "differential":
        opt, ref = checks.optimized(small), checks.reference(small)[0]
        out["optimized"], out["reference"] = opt.to_json(), ref.to_json()
        out["difference"] = difference(opt, ref)
    return out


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
    lines = []
    for r in reports:
        checks = ", ".join(f"{k} {r['checks'][k] - r['failed'][k]}/{r['checks'][k]}"
                           for k in r["checks"])
        lines.append(f"{r['device']}: {r['plans']} plans ({r['accepted']} accepted, "
                     f"{r['rejected']} rejected, {r['input']} refused as input) in "
                     f"{r['seconds']:.1f} s; passed: {checks}")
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
