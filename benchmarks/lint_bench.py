"""Benchmark of `macoplanner lint`: seconds per 1,000 spec lines, and the CLI's cold start.

Generates a folder of realistic devices (states, controls with layout, action rules, modes and
an FSM, a procedure, safety clauses, parameters, relations, template and raw LTLf rules, tests,
every item citing a generated manual with a quote) totalling `--lines` lines, then measures:

- in-process `lint` of the folder (load + static checks + rendering), median of `--runs` runs
  after one warm-up, with the load/check split;
- a cold `macoplanner lint FOLDER` in a fresh interpreter (what a CI job pays);
- the cold start of `macoplanner lint --help` against `python -c pass`, as ratio and difference;
- in-process `lint` of the shipped specs (`specs/`, semantic checks included).

Target (issue): at most 2 s for 5,000 lines. `--check` exits 1 when the target is missed.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import io
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S_PER_5000 = 2.0
SHIPPED = Path(__file__).resolve().parent.parent / "specs"


# ------------------------------------------------------------------ spec generation


def device_text(i: int, aux: int) -> tuple[str, str]:
    """One device (spec, manual) with `aux` auxiliary switch circuits; clean under lint."""
    man: list[str] = []

    def cite(text: str, quote: str | None = None) -> str:
        man.append(text)
        q = f' "{quote}"' if quote else ""
        return f"@man:{len(man)}{q}"

    s = [f"# Generated device {i}: {aux} auxiliary circuits.", f"device dev{i} {{",
         f'  title "Generated panel {i}"', f'  manual man "dev{i}.md"']
    s += [
        "  state engine: enum {STOPPED, CRANKING, RUNNING} = STOPPED "
        + cite("The engine is stopped, cranking or running.", "stopped, cranking or running"),
        "  state load: enum {OFF, ON} = OFF " + cite("The main load is off or on."),
        "  state voltage_ok: bool = false " + cite("Voltage is OK once the alternator runs."),
        "  state temp_c: number degC [-40, 150] = 20 degC "
        + cite("Coolant temperature ranges from -40 to 150 degC.", "from -40 to 150 degC"),
        "  state run_s: number s [0, 86400] = 0 s "
        + cite("The hour meter counts seconds of unloaded running."),
        "  state speed_hz: number Hz [0, 60] = 0 Hz "
        + cite("The output frequency ranges from 0 to 60 Hz.", "from 0 to 60 Hz"),
        "  control START: button {",
        '    label "START"', "    at 20, 20 mm", "    size 16 mm", "    color green",
        "    force 4 N",
        "  } " + cite("The green START button cranks the engine.", "green START button"),
        "  control STOP: button {", '    label "STOP"', "    at 50, 20 mm", "    size 16 mm",
        "  } " + cite("The STOP button stops the engine."),
        "  control LOAD_SWITCH: switch {OFF, ON} {", "    at 80, 20 mm", "    size 12 x 24 mm",
        "    bind load",
        "  } " + cite("The LOAD switch connects the main load.", "connects the main load"),
        "  control SPEED_KNOB: knob [0, 60] Hz {", "    at 110, 20 mm", "    size 20 mm",
        "    bind speed_hz", "    rotation 0 .. 270 deg",
        "  } " + cite("The SPEED knob sets the frequency."),
        "  control LED_RUN: led {", "    at 20, 50 mm", "    size 5 mm",
        "    lit when engine == RUNNING",
        "  } " + cite("The RUN lamp is lit while the engine runs.", "lit while the engine runs"),
        "  action press(START) {",
        '    requires engine == STOPPED else "the engine is already running"',
        "    set engine = CRANKING",
        "  } " + cite("Pressing START cranks a stopped engine."),
        "  auto crank_done when engine == CRANKING { set engine = RUNNING set voltage_ok = true } "
        + cite("Cranking ends when the engine runs."),
        "  action press(STOP) {", "    requires load == OFF", "    set engine = STOPPED",
        "    set voltage_ok = false", "    set run_s = 0 s",
        "  } " + cite("Pressing STOP stops the engine.", "stops the engine"),
        "  action toggle(LOAD_SWITCH, ON) { requires voltage_ok } "
        + cite("Switch the load on only when the voltage is OK."),
        "  action rotate(SPEED_KNOB, *) { requires $value <= 60 Hz set speed_hz = $value } "
        + cite("Turn the SPEED knob to set the frequency."),
        "  action wait { set run_s += $seconds when engine == RUNNING & load == OFF } "
        + cite("Unloaded running time accumulates while the load is off."),
    ]
    modes = cite("Modes: stopped, cranking, running without load, running with load.")
    s += [
        f"  mode STOPPED_MODE = engine == STOPPED {modes}",
        f"  mode CRANKING_MODE = engine == CRANKING {modes}",
        f"  mode NO_LOAD = engine == RUNNING & load == OFF {modes}",
        f"  mode WITH_LOAD = engine == RUNNING & load == ON {modes}",
        "  fsm modes {", "    initial STOPPED_MODE",
        f"    transition STOPPED_MODE -> CRANKING_MODE on press(START) {modes}",
        f"    transition CRANKING_MODE -> NO_LOAD on auto {modes}",
        f"    transition NO_LOAD -> WITH_LOAD on toggle(LOAD_SWITCH, ON) when voltage_ok {modes}",
        f"    transition WITH_LOAD -> NO_LOAD on toggle(LOAD_SWITCH, OFF) {modes}",
        f"    transition NO_LOAD -> STOPPED_MODE on press(STOP) {modes}",
        f"  }} {modes}",
        "  mode COLD = temp_c < 20 degC " + cite("Below 20 degC the engine is cold."),
        "  mode WARM = temp_c >= 293.15 K " + cite("From 20 degC on the engine is warm."),
        "  fsm climate {", "    initial COLD", "    transition COLD -> WARM on auto",
        "    transition WARM -> COLD on auto",
        "  } " + cite("The engine warms up and cools down by itself."),
    ]
    proc = cite("Procedure: stop the generator.", "stop the generator")
    s += ['  procedure STOP_GEN "Stop the generator" {',
          "    precondition engine == RUNNING " + cite("Only a running generator is stopped."),
          "    step 1: toggle(LOAD_SWITCH, OFF) post load == OFF " + cite("1. Load off."),
          "    step 2: wait(5 min) when temp_c > 30 degC " + cite("2. Cool down 5 minutes."),
          "    step 3: press(STOP) post engine == STOPPED retry 2 every 5 s "
          + cite("3. Press STOP."),
          "    step 4: verify(LED_RUN == OFF) guard LED_RUN == ON then abort "
          + cite("4. The RUN lamp goes out."),
          f"  }} {proc}"]
    s += [
        "  safety no_stop_with_load: when load == ON forbid press(STOP) "
        + cite("WARNING: never stop the engine with the load on."),
        "  parameter cooldown: [300, 900] s nominal 5 min tolerance 10 s "
        + cite("The cool-down lasts 300 to 900 s.", "300 to 900 s"),
        "  parameter speed_set: [5, 50] Hz nominal 30 Hz tolerance 0.5 Hz for SPEED_KNOB "
        + cite("Set the frequency between 5 and 50 Hz."),
        "  relation START left_of STOP " + cite("START is left of STOP."),
        "  relation LED_RUN indicates engine " + cite("The RUN lamp shows the engine state."),
        "  rule load_off_first = G(press(STOP) -> load == OFF) "
        + cite("Switch the load off before pressing STOP.", "before pressing STOP"),
        "  rule voltage_first: require voltage_ok before toggle(LOAD_SWITCH, ON) "
        + cite("The load needs voltage."),
        "  rule no_double_start: forbid press(START) when engine == RUNNING "
        + cite("Do not press START while running."),
        "  rule cool_enough: invariant temp_c <= 120 degC " + cite("Never exceed 120 degC."),
    ]
    for j in range(aux):
        n = f"AUX_{j}"
        x, y = 20 + 30 * (j % 8), 90 + 40 * (j // 8)
        s += [
            f"  state aux_{j}: enum {{OFF, ON}} = OFF "
            + cite(f"Auxiliary circuit {j} is off or on.", f"circuit {j} is off or on"),
            f"  control {n}: switch {{OFF, ON}} {{",
            f'    label "AUX {j}"', f"    at {x}, {y} mm", "    size 10 x 20 mm",
            f"    bind aux_{j}",
            "  } " + cite(f"The AUX {j} switch powers auxiliary circuit {j}."),
            f"  action toggle({n}, ON) {{ requires engine == RUNNING & voltage_ok }} "
            + cite(f"Switch AUX {j} on only while running with voltage OK."),
            f"  safety aux_{j}_off_when_stopped: when engine == STOPPED forbid toggle({n}, ON) "
            + cite(f"WARNING: AUX {j} stays off while the engine is stopped."),
            f"  rule aux_{j}_needs_run = G(toggle({n}, ON) -> engine == RUNNING & voltage_ok) "
            + cite(f"AUX {j} needs a running engine.", "needs a running engine"),
            f"  relation {n} uses engine " + cite(f"AUX {j} depends on the engine."),
            f"  test aux_{j}_rejected_when_stopped {{",
            "    steps {", f"      toggle({n}, ON)", "    }",
            f"    expect rejected {{ aux_{j}_off_when_stopped at 1 }}", "  }",
        ]
    s += ["  test stop_with_load_rejected {", "    given engine = RUNNING, load = ON",
          "    steps {", "      press(STOP)", "    }",
          "    expect rejected { load_off_first at 1 }", "  }",
          "  test stop_procedure { given engine = RUNNING, voltage_ok = true  run STOP_GEN "
          "expect accepted }", "}"]
    return "\n".join(s) + "\n", "\n".join(man) + "\n"


def generate(folder: Path, lines: int, aux: int = 12) -> tuple[int, int]:
    """Write devices into `folder` until they total at least `lines` lines."""
    total = i = 0
    while total < lines:
        spec, manual = device_text(i, aux)
        (folder / f"dev{i}.maco").write_text(spec)
        (folder / f"dev{i}.md").write_text(manual)
        total += spec.count("\n")
        i += 1
    return total, i


# ------------------------------------------------------------------ measurements


def lint_in_process(folder: Path) -> dict[str, float]:
    """One in-process lint with rendering: wall and CPU seconds, and the load/check split."""
    from macoplanner.cli.lint import run_lint
    from macoplanner.compiler.lint.checks import static_checks
    from macoplanner.grammar.loader import load_spec

    gc.collect()
    t0 = time.perf_counter()
    result = load_spec([folder])
    t1 = time.perf_counter()
    static_checks(result)
    t2 = time.perf_counter()
    del result
    gc.collect()
    args = argparse.Namespace(paths=[str(folder)], format="human", fail_level="error",
                              summary=True, explain=None, no_semantic=False)
    w, c = time.perf_counter(), time.process_time()
    with contextlib.redirect_stdout(io.StringIO()):
        rc = run_lint(args)
    return {"rc": rc, "wall": time.perf_counter() - w, "cpu": time.process_time() - c,
            "load": t1 - t0, "check": t2 - t1}


def cold(cmd: list[str], runs: int) -> tuple[float, float]:
    """Median wall and CPU seconds of a command in a fresh process."""
    walls, cpus = [], []
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(cmd, check=False, capture_output=True)
        walls.append(time.perf_counter() - t)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return statistics.median(walls), statistics.median(cpus)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lines", type=int, default=5000)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--check", action="store_true", help="exit 1 if the target is missed")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="lint-bench-") as tmp:
        folder = Path(tmp)
        lines, devices = generate(folder, args.lines)
        first = lint_in_process(folder)
        if first["rc"] != 0:
            print(f"generated spec is not lint-clean (exit {first['rc']})", file=sys.stderr)
            return 2
        runs = [lint_in_process(folder) for _ in range(args.runs)]
        shipped = statistics.median(lint_in_process(SHIPPED)["wall"] for _ in range(args.runs))
        med = {k: statistics.median(r[k] for r in runs) for k in ("wall", "cpu", "load",
                                                                 "check")}
        py = [sys.executable]
        cli = [*py, "-m", "macoplanner.cli", "lint"]
        cold_lint = cold([*cli, str(folder)], args.runs)
        help_s = cold([*cli, "--help"], args.runs)
        bare = cold([*py, "-c", "pass"], args.runs)
    per_k = med["wall"] / lines * 1000
    print(f"spec: {lines} lines in {devices} devices; {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.1f} (wall times suffer on a busy machine; CPU times less)")
    print(f"lint in-process, first run: {first['wall']:.3f} s wall")
    print(f"lint in-process, median of {args.runs}: {med['wall']:.3f} s wall "
          f"({med['cpu']:.3f} s CPU) = {per_k:.3f} s per 1,000 lines; "
          f"load (parse + IR) {med['load']:.3f} s, static checks {med['check']:.3f} s")
    print(f"lint in-process of the shipped specs ({SHIPPED.name}/), median: {shipped:.3f} s wall")
    print(f"lint cold CLI (fresh interpreter), median: {cold_lint[0]:.3f} s wall "
          f"({cold_lint[1]:.3f} s CPU)")
    print(f"cold start: `lint --help` {help_s[0] * 1000:.0f} ms vs `python -c pass` "
          f"{bare[0] * 1000:.0f} ms: ratio {help_s[0] / bare[0]:.1f}x, difference "
          f"{(help_s[0] - bare[0]) * 1000:.0f} ms (CPU {help_s[1] * 1000:.0f} vs "
          f"{bare[1] * 1000:.0f} ms)")
    scaled = per_k * 5
    ok = scaled <= TARGET_S_PER_5000
    print(f"target <= {TARGET_S_PER_5000:.1f} s per 5,000 lines (in-process median): "
          f"{'met' if ok else 'MISSED'} ({scaled:.2f} s)")
    return 0 if ok or not args.check else 1


if __name__ == "__main__":
    sys.exit(main())
