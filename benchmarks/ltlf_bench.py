"""LTLf engine benchmark: translation time and DFA size against MONA and flloat.

    .venv/bin/python benchmarks/ltlf_bench.py [--quick] [--no-flloat] [--json OUT.json]

For each family and growing n it prints our translation time, MONA's (the `mona` process
alone, on the WS1S program ltlf2dfa writes), their ratio, our minimal DFA's size and MONA's.
MONA's automaton has a state 0 that reads a leading letter which is not part of the trace; the
column `mona` counts the states reachable from where the trace starts (`mona.trace_states`),
`raw` is MONA's own count. flloat's DFA construction is timed for small n only (it is
exponential and slow), under a per-call time budget.

Then trace-checking throughput: positions per second of a precompiled DFA (cached steps),
of `ProductRunner` over the separate rules, and of the reference evaluator.

Then the shipped device specs' rule sets (`--specs DIR`, default `specs/`): per device, the
conjunction of its future-only rules against MONA, and the conjunction of all its rules (past
operators included, which MONA's LTLf encoding lacks) on our side only; `separate s` is the time
to compile the rules one by one, which is what the checker does.

`bench_rule_sets(formula_lists)` benchmarks arbitrary rule sets the same way.

The until chains `u0 U (u1 U (... U un))` have n + 2 minimal states; they are the case where
a translation that treats closure values as independent blows up (2^n residuals). MONA is run
on them up to n = 16 only: its time on ltlf2dfa's encoding doubles with each U (n = 12: ~1 s,
n = 16: ~19 s, n = 32: over 120 s).

Then the start-up cost: a fresh interpreter translating the one-atom formula `a` (the engine's
import, the first translation, the whole process) against MONA's whole process on `a`.

Targets (issue 4): our DFAs are never larger than MONA's; the invariant conjunctions up to
n = 8 translate within 3x of MONA's time; 4 conjoined invariants translate in < 0.1 s.
Until chains: n + 2 states up to n = 64 (as many as MONA's where it runs), within MONA's time,
n = 64 in < 0.1 s; the first translation in a fresh process within MONA's whole process.
`--check` exits 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from macoplanner.compiler.ltlf import dfa as dfa_mod
from macoplanner.compiler.ltlf import mona
from macoplanner.compiler.ltlf.dfa import compile_dfa
from macoplanner.compiler.ltlf.product import ProductRunner
from macoplanner.compiler.ltlf.reference import holds
from macoplanner.grammar.ltlf import parse_formula
from macoplanner.ir_schema.ltlf import And, Atom, Formula, has_past

SPECS = Path(__file__).resolve().parent.parent / "specs"


def inv(n: int) -> str:
    return " & ".join(f"G(p{i} -> X q{i})" for i in range(n))


def resp(n: int) -> str:
    return " & ".join(f"G(r{i} -> F g{i})" for i in range(n))


def seq(n: int) -> str:
    text = f"a{n - 1}"
    for i in range(n - 2, -1, -1):
        text = f"a{i} & X F({text})"
    return f"F({text})"


def prec(n: int) -> str:
    return " & ".join(f"(!b{i} U a{i})" for i in range(n))


def nxt(n: int) -> str:
    return "X " * n + "a"


def until(n: int) -> str:
    """`u0 U (u1 U (... U un))`: n untils (atoms of its own, so that the global atom order
    the other families set up is not disturbed)."""
    text = f"u{n}"
    for i in range(n - 1, -1, -1):
        text = f"u{i} U ({text})"
    return text


UNTIL = "until chain u0 U (u1 U ...)"

FAMILIES: dict[str, tuple[Callable[[int], str], list[int], list[int]]] = {
    # name: (generator, n values, n values with --quick)
    "invariants G(p->Xq)": (inv, [1, 2, 4, 6, 8], [1, 2, 4]),
    "response G(r->Fg)": (resp, [1, 2, 4, 6, 8], [1, 2, 4]),
    "ordered F(a1 & X F(a2 ...))": (seq, [2, 4, 8, 12, 16], [2, 4, 8]),
    "precedence !b U a (n conj.)": (prec, [1, 2, 4, 8], [1, 2, 4]),
    "nested next X^n a": (nxt, [1, 2, 4, 8, 16, 32], [1, 4, 16]),
    UNTIL: (until, [4, 8, 16, 32, 64], [4, 8, 64]),
}
#: Largest n MONA is asked about, per family (see the module docstring).
MONA_MAX_N: dict[str, int] = {UNTIL: 16}


def time_ours(f: Formula, repeat: int = 3) -> tuple[float, int]:
    """Median translation time (cache cleared each run) and the minimal DFA's size."""
    times = []
    d = None
    for _ in range(repeat):
        dfa_mod._compile.cache_clear()
        t = time.perf_counter()
        d = compile_dfa(f)
        times.append(time.perf_counter() - t)
    assert d is not None
    return statistics.median(times), d.num_states


def time_mona(f: Formula, repeat: int = 3, timeout: float = 120.0) -> tuple[float, int, int]:
    """Median MONA process time, MONA's trace-automaton size, MONA's raw state count."""
    times = []
    m = None
    for _ in range(repeat):
        m = mona.compile_with_mona(f, timeout=timeout)
        times.append(m.seconds)
        if m.seconds > 5:  # one slow run is enough
            break
    assert m is not None
    return statistics.median(times), m.trace_states, m.num_states


class _Timeout(Exception):
    pass


def time_flloat(text_ltlf2dfa: str, budget_s: int) -> tuple[float, int] | None:
    """flloat's DFA construction, or None when it exceeds the budget (SIGALRM)."""
    from flloat.parser.ltlf import LTLfParser

    def alarm(_sig: int, _frame: Any) -> None:
        raise _Timeout

    old = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(budget_s)
    try:
        f = LTLfParser()(text_ltlf2dfa)
        t = time.perf_counter()
        a = f.to_automaton()
        return time.perf_counter() - t, len(a.states)
    except _Timeout:
        return None
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def bench_formula(name: str, n: int | str, f: Formula, *, use_flloat: bool,
                  flloat_budget: int, use_mona: bool = True) -> dict[str, Any]:
    ours_s, ours_n = time_ours(f)
    row: dict[str, Any] = {"family": name, "n": n, "ours_s": ours_s, "ours_states": ours_n}
    if not use_mona:
        row.update(mona_error="not run (exponential on this family)")
    elif mona.available():
        try:
            m_s, m_n, m_raw = time_mona(f)
            row.update(mona_s=m_s, mona_states=m_n, mona_raw_states=m_raw,
                       ratio=ours_s / m_s if m_s > 0 else float("inf"))
        except Exception as e:  # timeouts, unsupported operators
            row.update(mona_error=f"{type(e).__name__}: {e}")
    if use_flloat:
        got = time_flloat(mona.to_ltlf2dfa(f, {}), flloat_budget)
        row.update(flloat_s=got[0] if got else None, flloat_states=got[1] if got else None)
    return row


def _fmt(v: Any, spec: str = ".4f") -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return format(v, spec)
    return str(v)


def print_table(rows: Sequence[dict[str, Any]], out: Any = sys.stdout) -> None:
    head = (f"{'family':30} {'n':>4} {'ours s':>9} {'MONA s':>9} {'ours/MONA':>9} "
            f"{'ours':>6} {'mona':>6} {'raw':>6} {'flloat s':>9} {'flloat':>6}")
    print(head, file=out)
    print("-" * len(head), file=out)
    for r in rows:
        print(f"{r['family'][:30]:30} {r['n']!s:>4} {_fmt(r['ours_s']):>9} "
              f"{_fmt(r.get('mona_s')):>9} {_fmt(r.get('ratio'), '.2f'):>9} "
              f"{r['ours_states']:>6} {_fmt(r.get('mona_states')):>6} "
              f"{_fmt(r.get('mona_raw_states')):>6} {_fmt(r.get('flloat_s')):>9} "
              f"{_fmt(r.get('flloat_states')):>6}", file=out)
        if "mona_error" in r:
            print(f"    MONA: {r['mona_error']}", file=out)


def bench_families(quick: bool, use_flloat: bool, flloat_budget: int) -> list[dict[str, Any]]:
    rows = []
    for name, (gen, ns, qns) in FAMILIES.items():
        flloat_ok = use_flloat
        for n in (qns if quick else ns):
            row = bench_formula(name, n, parse_formula(gen(n)), use_flloat=flloat_ok,
                                flloat_budget=flloat_budget,
                                use_mona=n <= MONA_MAX_N.get(name, n))
            if flloat_ok and row.get("flloat_s") is None:
                flloat_ok = False  # larger n would only time out again
            rows.append(row)
    return rows


def bench_rule_sets(formula_lists: Sequence[Sequence[str | Formula]], *,
                    use_flloat: bool = False, flloat_budget: int = 10,
                    name: str = "rule set") -> list[dict[str, Any]]:
    """Benchmark sets of rules (formulas or their texts), e.g. a device spec's: each set as one
    conjunction (against MONA when it is future-only), plus `separate_s`, the time to compile
    its rules one by one (what the checker does)."""
    rows = []
    for k, rules in enumerate(formula_lists):
        fs = [r if isinstance(r, Formula) else parse_formula(r) for r in rules]
        dfa_mod._compile.cache_clear()
        t = time.perf_counter()
        for f in fs:
            compile_dfa(f)
        separate = time.perf_counter() - t
        conj = fs[0]
        for f in fs[1:]:
            conj = And(conj, f)
        label = f"{name} {k}"
        if has_past(conj):
            ours_s, ours_n = time_ours(conj)
            row: dict[str, Any] = {"family": label, "n": len(fs), "ours_s": ours_s,
                                   "ours_states": ours_n, "mona_error": "past operators"}
        else:
            row = bench_formula(label, len(fs), conj, use_flloat=use_flloat,
                                flloat_budget=flloat_budget)
        row["separate_s"] = separate
        rows.append(row)
    return rows


def bench_devices(specs: Path, *, use_flloat: bool = False,
                  flloat_budget: int = 10) -> list[dict[str, Any]]:
    """The rule sets of the device specs under `specs`: future-only rules against MONA, then
    all rules (ours only where some use past operators)."""
    from macoplanner.grammar.loader import load_spec

    rows = []
    loaded = load_spec(sorted(specs.glob("*.maco")))
    for d in loaded.spec.devices:
        formulas = [r.formula for r in d.rules]
        future = [f for f in formulas if not has_past(f)]
        sets = [(f"spec {d.name} future", future)]
        if len(future) < len(formulas):
            sets.append((f"spec {d.name} all", formulas))
        for name, rules in sets:
            if rules:
                rows += bench_rule_sets([rules], use_flloat=use_flloat,
                                        flloat_budget=flloat_budget, name=name)
    for r in rows:
        r["family"] = r["family"].rsplit(" ", 1)[0]  # one set per name: drop its index
    return rows


_STARTUP = """
import json, time
t0 = time.perf_counter()
from macoplanner.ir_schema.ltlf import Atom
from macoplanner.compiler.ltlf.dfa import compile_dfa
t1 = time.perf_counter()
compile_dfa(Atom("a"))
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "first_s": t2 - t1}))
"""


def bench_startup(repeat: int = 5) -> dict[str, Any]:
    """Medians over fresh interpreters translating `a`: `import_s` (the engine's import),
    `first_s` (the first translation), `process_s` (the whole process, interpreter start-up
    included); against `mona_s`, MONA's whole process on `a`, as `first_ratio` and
    `process_ratio`."""
    import macoplanner

    src = str(Path(macoplanner.__file__).resolve().parent.parent)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (src, os.environ.get("PYTHONPATH")) if p))
    runs = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", _STARTUP], capture_output=True, text=True,
                             check=True, env=env).stdout
        runs.append({**json.loads(out), "process_s": time.perf_counter() - t})
    row: dict[str, Any] = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    if mona.available():
        m_s = time_mona(Atom("a"), repeat=repeat)[0]
        row.update(mona_s=m_s, first_ratio=row["first_s"] / m_s,
                   process_ratio=row["process_s"] / m_s)
    return row


def print_startup(row: dict[str, Any], out: Any = sys.stdout) -> None:
    print("start-up, the one-atom formula `a` in a fresh interpreter (medians):", file=out)
    print(f"  import of the engine:          {row['import_s']:.4f} s", file=out)
    for key, label in (("first", "first translation:           "),
                       ("process", "whole process (interpreter):")):
        line = f"  {label}   {row[key + '_s']:.4f} s"
        if "mona_s" in row:
            line += f"   MONA's whole process {row['mona_s']:.4f} s, ratio {row[key + '_ratio']:.2f}"
        print(line, file=out)


def bench_throughput(n_traces: int = 2000, length: int = 50, seed: int = 7) -> dict[str, float]:
    """Positions per second: precompiled DFA, ProductRunner over the 4 rules, reference.

    The traces satisfy the rules (each p_i is answered by q_i at the next position), so every
    checker has to read every position: a violated trace would let the reference evaluator
    stop at the first counterexample and flatter it."""
    rng = random.Random(seed)
    traces = []
    for _ in range(n_traces):
        tr: list[set[str]] = [set() for _ in range(length)]
        for k in range(length - 1):
            for i in range(4):
                if rng.random() < 0.3:
                    tr[k].add(f"p{i}")
                    tr[k + 1].add(f"q{i}")
                if rng.random() < 0.1:
                    tr[k].add(f"q{i}")
        traces.append([frozenset(x) for x in tr])
    f = parse_formula(inv(4))
    d = compile_dfa(f)
    step = d.compiled_step()
    positions = n_traces * length

    t = time.perf_counter()
    accepted = 0
    for tr in traces:
        s = d.initial
        for letter in tr:
            s = step(s, letter)
        accepted += s in d.accepting
    dfa_rate = positions / (time.perf_counter() - t)
    assert accepted == n_traces

    runner = ProductRunner([compile_dfa(f"G(p{i} -> X q{i})") for i in range(4)])
    t = time.perf_counter()
    for tr in traces:
        runner.run(tr)
    runner_rate = positions / (time.perf_counter() - t)

    sample = traces[: max(1, n_traces // 20)]
    t = time.perf_counter()
    for tr in sample:
        assert holds(f, tr)
    ref_rate = len(sample) * length / (time.perf_counter() - t)
    return {"dfa_positions_per_s": dfa_rate, "runner_positions_per_s": runner_rate,
            "reference_positions_per_s": ref_rate}


def bench_parsing(n: int = 2000) -> float:
    """Formulas parsed per second (rule-sized texts with rich atoms, each text new)."""
    texts = [f"G(press(B{i}) -> load == OFF & X (a{i} U temp_c <= {i} degC))" for i in range(n)]
    t = time.perf_counter()
    for text in texts:
        parse_formula(text)
    return n / (time.perf_counter() - t)


def targets(rows: Sequence[dict[str, Any]], startup: dict[str, Any] | None = None
            ) -> list[tuple[str, str, str]]:
    """(target, "met" | "MISSED" | "not measured", evidence) for each target."""
    def status(measured: bool, ok: bool) -> str:
        return "not measured" if not measured else "met" if ok else "MISSED"

    compared = [r for r in rows if "mona_states" in r]
    larger = [f"{r['family']} n={r['n']}" for r in compared
              if r["ours_states"] > r["mona_states"]]
    invariants = [r for r in compared if r["family"].startswith("invariants")]
    worst = max((r["ratio"] for r in invariants), default=float("inf"))
    top = max((r["n"] for r in invariants), default=0)
    four = [r["ours_s"] for r in rows if r["family"].startswith("invariants") and r["n"] == 4]
    return [
        ("never larger than MONA's minimal DFA", status(bool(compared), not larger),
         f"{len(compared)} rows compared" + (f"; larger: {', '.join(larger)}" if larger else "")),
        ("invariants up to n = 8 within 3x MONA's time", status(top >= 8, worst <= 3.0),
         f"worst ratio {worst:.2f}, n up to {top}"),
        ("4 conjoined invariants in < 0.1 s", status(bool(four), bool(four) and four[0] < 0.1),
         f"{four[0]:.4f} s" if four else "n = 4 not run"),
        *_until_targets(rows, status), _startup_target(startup, status),
    ]


def _until_targets(rows: Sequence[dict[str, Any]], status: Callable[[bool, bool], str]
                   ) -> list[tuple[str, str, str]]:
    chains = [r for r in rows if r["family"] == UNTIL]
    top = max((r["n"] for r in chains), default=0)
    wrong = [f"n={r['n']}: {r['ours_states']}" + (f" vs MONA {r['mona_states']}"
                                                  if "mona_states" in r else "")
             for r in chains if r["ours_states"] != r["n"] + 2
             or r.get("mona_states", r["ours_states"]) != r["ours_states"]]
    timed = [r for r in chains if "ratio" in r]
    worst = max((r["ratio"] for r in timed), default=float("inf"))
    big = [r["ours_s"] for r in chains if r["n"] == 64]
    return [
        ("until chains: n + 2 states up to n = 64, as many as MONA's",
         status(top >= 64, not wrong), f"n up to {top}" + (f"; wrong: {', '.join(wrong)}"
                                                          if wrong else "")),
        ("until chains within MONA's time (where MONA runs)", status(bool(timed), worst <= 1.0),
         f"worst ratio {worst:.3f}, MONA up to n = {max((r['n'] for r in timed), default=0)}"),
        ("until chain n = 64 in < 0.1 s", status(bool(big), bool(big) and big[0] < 0.1),
         f"{big[0]:.4f} s" if big else "n = 64 not run"),
    ]


def _startup_target(startup: dict[str, Any] | None, status: Callable[[bool, bool], str]
                    ) -> tuple[str, str, str]:
    measured = startup is not None and "first_ratio" in startup
    return ("first translation in a fresh process within MONA's whole process",
            status(measured, measured and startup["first_ratio"] <= 1.0),  # type: ignore[index]
            f"{startup['first_s']:.4f} s vs {startup['mona_s']:.4f} s"  # type: ignore[index]
            if measured else "not run")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small n only")
    ap.add_argument("--no-flloat", action="store_true", help="skip flloat")
    ap.add_argument("--flloat-budget", type=int, default=20, help="seconds per flloat call")
    ap.add_argument("--specs", type=Path, default=SPECS, metavar="DIR",
                    help="device specs whose rule sets are benchmarked (default: specs/)")
    ap.add_argument("--check", action="store_true", help="exit 1 when a target is missed")
    ap.add_argument("--json", metavar="OUT", help="also write the results as JSON")
    args = ap.parse_args(argv)
    if not mona.available():
        print("note: `mona` not found; MONA columns are empty", file=sys.stderr)
    compile_dfa("G(warm -> X up)")  # first-use costs (BDD managers, grammar) out of the timings
    use_flloat = not args.no_flloat
    if use_flloat:
        try:
            import flloat  # noqa: F401
        except ImportError:
            use_flloat = False
    rows = bench_families(args.quick, use_flloat, args.flloat_budget)
    print_table(rows)
    devices = bench_devices(args.specs, use_flloat=use_flloat, flloat_budget=args.flloat_budget)
    print()
    print("device rule sets, n = number of rules, conjoined:")
    print_table(devices)
    for r in devices:
        print(f"  {r['family']}: {r['n']} rules compiled one by one in {r['separate_s']:.4f} s")
    thr = bench_throughput(n_traces=500 if args.quick else 2000)
    print()
    print("trace checking, G(p_i -> X q_i) for 4 rules, traces of 50 positions:")
    print(f"  precompiled DFA (cached steps): {thr['dfa_positions_per_s']:>12,.0f} positions/s")
    print(f"  ProductRunner over 4 DFAs:      {thr['runner_positions_per_s']:>12,.0f} positions/s")
    print(f"  reference evaluator:            {thr['reference_positions_per_s']:>12,.0f} "
          "positions/s")
    thr["parse_formulas_per_s"] = bench_parsing()
    print(f"parsing rule-sized formulas:      {thr['parse_formulas_per_s']:>12,.0f} formulas/s")
    print()
    startup = bench_startup(repeat=3 if args.quick else 5)
    print_startup(startup)
    print()
    met = targets([*rows, *devices], startup)
    for name, state, evidence in met:
        print(f"target {name}: {state} ({evidence})")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"families": rows, "devices": devices, "throughput": thr,
                       "startup": startup,
                       "targets": [{"target": n, "status": st, "evidence": e}
                                   for n, st, e in met]},
                      fh, indent=2)
    return 1 if args.check and any(state == "MISSED" for _, state, _ in met) else 0


if __name__ == "__main__":
    sys.exit(main())
