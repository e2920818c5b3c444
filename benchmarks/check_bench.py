"""Verifier throughput and start-up (run: `python benchmarks/check_bench.py [--quick]`).

* verified plans per second (one core) for plans of 10, 50 and 200 steps on each device, with
  the device precompiled. Plans are random walks over the device's actions that only take a
  step whose preconditions hold in the predicted state, so every plan is rolled out to its
  end (a random sequence would mostly stop at its first failing precondition and flatter the
  figure); their verdicts are reported too;
* spec compile time (CPU seconds, imports included): cold (parse + IR + units + DFAs,
  `--no-cache`) and cached (unpickling the compiled model), each in a fresh process;
* cold start of `macoplanner check` (warm compile cache) against `python -c pass`, in the
  same run, as medians.

Specs: the shipped ones in specs/ if present, else the checker's fixtures.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "specs"
FIXTURES = ROOT / "tests" / "specs" / "checker"
TARGET_PLANS_PER_S = 5000  # twenty-step plans per second per core
TARGET_COLD_START_S = 0.5  # above the Python baseline


def spec_folder() -> Path:
    return SHIPPED if any(SHIPPED.glob("*.maco")) else FIXTURES


def alphabet(linked: Any) -> list[Any]:
    from macoplanner.compiler.semantics.patterns import Action
    from macoplanner.compiler.semantics.plans import normalize_one
    from macoplanner.ir_schema import kinds as K

    sym = linked.cd.symbols
    out: list[Any] = []
    for c in sym.controls.values():
        if "press" in c.actions:
            out.append(normalize_one(linked, "press", c.name, None, None, None, None, ()))
        positions = c.positions or (sym.slots[c.slot].values if c.slot is not None else ())
        if "toggle" in c.actions:
            out.extend(normalize_one(linked, "toggle", c.name, p, None, None, None, ())
                       for p in positions)
        if "rotate" in c.actions and c.range is not None and not positions:
            lo, hi = c.range
            out.extend(normalize_one(linked, "rotate", c.name, v, None, None, None, ())
                       for v in (lo + (hi - lo) * 0.25, lo + (hi - lo) * 0.5))
        if K.of(c.kind).lamp:
            out.append(normalize_one(linked, "verify", None, None, None, f"{c.name} == ON",
                                     None, ()))
    out.extend(Action("wait", seconds=s) for s in (1.0, 5.0, 60.0))
    out.append(normalize_one(linked, "move_to", next(iter(sym.controls)), None, None, None,
                             None, ()))
    return out


def walk(linked: Any, x0: list[Any], n: int, rnd: random.Random) -> list[Any]:
    """n actions, each one whose preconditions hold where it is taken."""
    from macoplanner.compiler.semantics.rollout import SpecModelError, rollout

    view = linked.view(False)
    acts = alphabet(linked)
    plan: list[Any] = []
    s = x0
    for _ in range(n):
        for _try in range(50):
            a = rnd.choice(acts)
            try:
                r = rollout(view, [a], s)
            except SpecModelError:
                continue
            if r.stopped is None:
                plan.append(a)
                s = r.final
                break
        else:
            plan.append(acts[-1])  # move_to: always possible
    return plan


def throughput(linked: Any, x0: list[Any], plans: list[list[Any]], seconds: float) -> tuple[
        float, dict[str, int]]:
    """Plans verified per CPU second of this process (the machine may be shared)."""
    from macoplanner.checker.verify import check

    verdicts = {"accepted": 0, "rejected": 0}
    for p in plans:  # warm the per-action caches, as a long-running verifier has them
        verdicts[check(linked, p, x0).verdict] += 1
    done = 0
    start = time.process_time()
    while True:
        for p in plans:
            check(linked, p, x0)
        done += len(plans)
        elapsed = time.process_time() - start
        if elapsed >= seconds:
            return done / elapsed, verdicts


def timed(cmd: list[str], env: dict[str, str], runs: int) -> tuple[float, float]:
    """Median wall time and median CPU time (user + sys) of a command."""
    import resource

    walls, cpus = [], []
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       check=False)
        walls.append(time.perf_counter() - t)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return statistics.median(walls), statistics.median(cpus)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter measurements")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = ap.parse_args()
    seconds = 0.5 if args.quick else 2.0
    runs = 3 if args.quick else 7

    from macoplanner.compiler.semantics.cache import load_devices
    from macoplanner.compiler.semantics.linked import LinkedDevice
    from macoplanner.ir_schema import kinds as K

    folder = spec_folder()
    results: dict[str, Any] = {"specs": str(folder.relative_to(ROOT)), "devices": {}}
    tmp = tempfile.mkdtemp(prefix="check-bench-")
    # Subprocesses run as an installed package would: with byte-code caches (kept out of the
    # source tree), even where the environment sets PYTHONDONTWRITEBYTECODE.
    env = {**os.environ, "MACOPLANNER_CACHE_DIR": tmp,
           "PYTHONPYCACHEPREFIX": str(Path(tmp) / "pycache")}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    py = sys.executable
    exe = str(Path(py).with_name("macoplanner"))
    print(f"specs: {results['specs']}  (python {sys.version.split()[0]}, one core)")
    devices = load_devices(str(folder), use_cache=False)
    for name, cd in sorted(devices.items()):
        linked = LinkedDevice(cd)
        x0 = list(cd.defaults)
        rnd = random.Random(20261213)
        row: dict[str, Any] = {}
        for n in (10, 20, 50, 200):
            plans = [walk(linked, x0, n, rnd) for _ in range(20 if n <= 50 else 8)]
            rate, verdicts = throughput(linked, x0, plans, seconds)
            row[f"plans_per_s_{n}"] = round(rate)
            row[f"verdicts_{n}"] = verdicts
        # CPU seconds of the fresh process, imports included (the machine may be shared)
        code = ("import sys,time;t=time.process_time();"
                "from macoplanner.compiler.semantics.cache import load_devices;"
                f"load_devices({str(folder)!r}, only={name!r}, use_cache=bool(int(sys.argv[1])));"
                "print(time.process_time()-t)")
        cold = [float(subprocess.run([py, "-c", code, "0"], env=env, capture_output=True,
                                     text=True, check=True).stdout) for _ in range(2)]
        subprocess.run([py, "-c", code, "1"], env=env, capture_output=True, check=True)
        cached = [float(subprocess.run([py, "-c", code, "1"], env=env, capture_output=True,
                                       text=True, check=True).stdout) for _ in range(runs)]
        row["compile_cold_s"] = round(min(cold), 3)
        row["compile_cached_s"] = round(statistics.median(cached), 4)
        results["devices"][name] = row
        print(f"{name:12s} plans/s: " + "  ".join(
            f"{n} steps {row[f'plans_per_s_{n}']:>7,}" for n in (10, 20, 50, 200))
            + f"   compile (cpu) cold {row['compile_cold_s']:.2f} s, cached "
            f"{row['compile_cached_s'] * 1000:.1f} ms")
    # cold start of the CLI, with a warm compile cache, against the bare interpreter
    name = sorted(devices)[0]
    plan = Path(tmp) / "plan.json"
    linked = LinkedDevice(devices[name])
    steps = [{"action": "move_to", "target": next(iter(devices[name].symbols.controls))}]
    plan.write_text(json.dumps({"device": name, "steps": steps}))
    cmd = [exe, "check", str(plan), "--specs", str(folder)]
    for _ in range(2):  # fills the compile cache and the byte-code caches
        subprocess.run(cmd, env=env, capture_output=True, check=False)
    verify_plan = Path(tmp) / "verify.json"
    led = next((c for c, i in devices[name].symbols.controls.items() if K.of(i.kind).lamp), None)
    vsteps = steps + ([{"action": "verify", "condition": f"{led} == OFF"}] if led else [])
    verify_plan.write_text(json.dumps({"device": name, "steps": vsteps}))
    base, base_cpu = timed([py, "-c", "pass"], env, runs)
    cli, cli_cpu = timed(cmd, env, runs)
    vcli, vcli_cpu = timed([exe, "check", str(verify_plan), "--specs", str(folder)], env, runs)
    direct, direct_cpu = timed([py, "-c", "import sys; from macoplanner.cli.check import "
                                "run, add_arguments; import argparse; p = "
                                "argparse.ArgumentParser(); add_arguments(p); "
                                "sys.exit(run(p.parse_args(sys.argv[1:])))",
                                str(plan), "--specs", str(folder)], env, runs)
    results["cold_start"] = {
        "python_s": round(base, 3), "python_cpu_s": round(base_cpu, 3),
        "macoplanner_check_s": round(cli, 3), "macoplanner_check_cpu_s": round(cli_cpu, 3),
        "with_verify_step_s": round(vcli, 3), "with_verify_step_cpu_s": round(vcli_cpu, 3),
        "check_verb_only_s": round(direct, 3), "check_verb_only_cpu_s": round(direct_cpu, 3),
        "above_python_s": round(cli - base, 3)}
    print(f"cold start (median wall / cpu): python -c pass {base:.3f} / {base_cpu:.3f} s; "
          f"macoplanner check {cli:.3f} / {cli_cpu:.3f} s (+{cli - base:.3f} s; target "
          f"+{TARGET_COLD_START_S} s); with a verify step {vcli:.3f} / {vcli_cpu:.3f} s; "
          f"the check verb without the CLI's other verbs {direct:.3f} / {direct_cpu:.3f} s")
    worst = min(r["plans_per_s_20"] for r in results["devices"].values())
    print(f"twenty-step plans per second, slowest device: {worst:,} (target "
          f"{TARGET_PLANS_PER_S:,})")
    if args.json:
        print(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
