"""Benchmark of the PDDL path: export time, Fast Downward solve time, plan lengths.

On the paper's PDDL diagnostic subset (50 reachable tasks generated deterministically from
random legal walks over the shipped devices, `compiler.pddl.tasksets.shipped_subset`):

- export time per task: exploring the task's abstraction (with the constraint refinement of
  `compiler.pddl.refine`) and building + printing its PDDL;
- Fast Downward solve time per task: the planner subprocess (translate + astar(blind())) on
  the final PDDL; median and max of both;
- plan length: the generated tasks' plans against the walk that produced them, and for every
  procedure task the Fast Downward plan against the procedure's own instantiated plan (all
  steps, and without its move_to/verify steps);
- `macoplanner reach` wall time (a fresh process, as a user pays it) on one demo task per device.

Targets (issue 6): `reach` on each demo task < 5 s; median solve <= 1 s. `--check` exits 1 when
a target is missed. `--json FILE` writes every figure.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REACH_TARGET_S = 5.0
SOLVE_MEDIAN_TARGET_S = 1.0

# One demo task per device, shipped for users in examples/<device>_task.json.
DEMO_TASKS = {f.name.removesuffix("_task.json"): json.loads(f.read_text(encoding="utf-8"))
              for f in sorted((ROOT / "examples").glob("*_task.json"))}


def _stats(xs: list[float]) -> dict[str, float]:
    return {"median": statistics.median(xs), "max": max(xs), "n": len(xs)} if xs else {}


def bench_subset(specs: str, n: int) -> dict:
    from macoplanner.compiler.pddl.loading import load_device
    from macoplanner.compiler.pddl.task import resolve
    from macoplanner.compiler.pddl.tasksets import shipped_subset
    from macoplanner.planner_bridge.fast_downward import solve_task

    t0 = time.perf_counter()
    tasks = shipped_subset(specs, n)
    gen_s = time.perf_counter() - t0
    handles: dict[str, object] = {}
    rows = []
    for t in tasks:
        h = handles.get(t.device) or handles.setdefault(t.device, load_device(specs, t.device))
        sol = solve_task(h, resolve(h.linked, t.initial_state, t.goal))  # type: ignore[attr-defined]
        rows.append({
            "task": t.name, "device": t.device, "reachable": sol.reachable,
            "export_s": sol.timings.get("explore", 0.0) + sol.timings.get("pddl", 0.0),
            "solve_s": sol.planner.seconds if sol.planner else 0.0,
            "plan_length": len(sol.actions), "walk_depth": t.length,
            "encoded": len(sol.enforced), "states": len(sol.exploration.nodes),
        })
    return {"generated_s": gen_s, "tasks": rows,
            "export": _stats([r["export_s"] for r in rows]),
            "solve": _stats([r["solve_s"] for r in rows]),
            "reachable": sum(r["reachable"] for r in rows)}


def bench_procedures(specs: str) -> dict:
    from macoplanner.compiler.pddl.loading import load_device
    from macoplanner.compiler.pddl.task import resolve
    from macoplanner.compiler.pddl.tasksets import SHIPPED_DEVICES, procedure_tasks
    from macoplanner.compiler.semantics.procedures import instantiate
    from macoplanner.grammar.loader import load_spec

    res = load_spec([specs])
    rows = []
    for name in SHIPPED_DEVICES:
        dev = res.spec.device(name)
        if dev is None:
            continue
        h = load_device(specs, name)
        for t in procedure_tasks(dev, h.linked):
            rt = resolve(h.linked, t.initial_state, t.goal)
            inst = instantiate(h.linked, dev, t.name, rt.x0).actions
            from macoplanner.planner_bridge.fast_downward import solve_task

            sol = solve_task(h, rt)
            rows.append({
                "procedure": t.name, "device": name, "reachable": sol.reachable,
                "plan_length": len(sol.actions), "procedure_length": len(inst),
                "procedure_acting_length": sum(a.primitive not in ("move_to", "verify")
                                               for a in inst),
                "solve_s": sol.planner.seconds if sol.planner else 0.0,
            })
    return {"rows": rows,
            "ratio_all": _stats([r["plan_length"] / r["procedure_length"] for r in rows
                                 if r["procedure_length"]]),
            "ratio_acting": _stats([r["plan_length"] / r["procedure_acting_length"]
                                    for r in rows if r["procedure_acting_length"]])}


def bench_reach(specs: str) -> dict:
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, task in DEMO_TASKS.items():
            if not (Path(specs) / f"{name}.maco").exists():
                continue
            f = Path(tmp) / f"{name}.json"
            f.write_text(json.dumps(task), encoding="utf-8")
            cmd = [sys.executable, "-m", "macoplanner.cli", "reach", str(f), "--specs", specs,
                   "--format", "json"]
            subprocess.run(cmd, capture_output=True, check=False)  # warm the checker cache
            t0 = time.perf_counter()
            p = subprocess.run(cmd, capture_output=True, text=True, check=False)
            wall = time.perf_counter() - t0
            doc = json.loads(p.stdout) if p.returncode in (0, 1) else {}
            out[name] = {"wall_s": wall, "exit": p.returncode,
                         "steps": len((doc.get("plan") or {}).get("steps", []))}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--specs", default=str(ROOT / "specs"))
    ap.add_argument("--tasks", type=int, default=50)
    ap.add_argument("--json", metavar="FILE", help="write every figure as JSON")
    ap.add_argument("--check", action="store_true", help="exit 1 when a target is missed")
    args = ap.parse_args(argv)

    subset = bench_subset(args.specs, args.tasks)
    procs = bench_procedures(args.specs)
    reach = bench_reach(args.specs)
    ex, so = subset["export"], subset["solve"]
    print(f"diagnostic subset: {len(subset['tasks'])} tasks (generated in "
          f"{subset['generated_s']:.1f} s), {subset['reachable']} solved and verified")
    print(f"  export (explore + PDDL): median {ex['median'] * 1000:.0f} ms, "
          f"max {ex['max'] * 1000:.0f} ms")
    print(f"  Fast Downward solve:     median {so['median'] * 1000:.0f} ms, "
          f"max {so['max'] * 1000:.0f} ms (target: median <= {SOLVE_MEDIAN_TARGET_S:g} s)")
    lengths = [r["plan_length"] for r in subset["tasks"]]
    same = sum(r["plan_length"] == r["walk_depth"] for r in subset["tasks"])
    print(f"  plan length: median {statistics.median(lengths):g}, max {max(lengths)}; "
          f"equal to the shortest distance in the walk's exploration for {same} of "
          f"{len(lengths)}")
    ra, rc = procs["ratio_all"], procs["ratio_acting"]
    print(f"procedure tasks: {len(procs['rows'])}, "
          f"{sum(r['reachable'] for r in procs['rows'])} solved and verified")
    if ra:
        print(f"  plan / procedure length: median {ra['median']:.2f} (all steps), "
              f"{rc['median']:.2f} (without move_to/verify)")
    print("reach on demo tasks (fresh process):")
    ok = True
    for name, r in reach.items():
        flag = "ok" if r["wall_s"] < REACH_TARGET_S and r["exit"] == 0 else "MISSED"
        ok &= flag == "ok"
        print(f"  {name:<12} {r['wall_s']:.2f} s, exit {r['exit']}, {r['steps']} steps  {flag}")
    ok &= so["median"] <= SOLVE_MEDIAN_TARGET_S and subset["reachable"] == len(subset["tasks"])
    if args.json:
        Path(args.json).write_text(json.dumps({"subset": subset, "procedures": procs,
                                               "reach": reach}, indent=2) + "\n")
    return 0 if ok or not args.check else 1


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "src"))
    sys.exit(main())
