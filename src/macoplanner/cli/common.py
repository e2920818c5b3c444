"""What every verb shares: the exit codes, the `--format` option and the one guard.

A verb's `run(args)` returns an `ExitCode` for its answer and raises for everything else; the
guard (`run_verb`, the only caller of a verb) maps what is raised: `UnusableInput` → its
diagnostics and exit 2, Ctrl-C → 130, a closed pipe → 0, anything else → "internal error" and
exit 3, never a verdict. Only the standard library and the diagnostic writers are imported
here, so registering the verbs stays cheap.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator, Sequence
from enum import IntEnum
from typing import Any

from macoplanner.grammar.diagnostics import UnusableInput, render_human, render_json, render_sarif

HUMAN_JSON = ("human", "json")
WITH_SARIF = ("human", "json", "sarif")
INTERRUPTED = 130  # 128 + SIGINT, what shells report for Ctrl-C


class ExitCode(IntEnum):
    OK = 0  # success: accepted, verified, reachable, formatted, no findings
    NO = 1  # the answer is no: rejected, findings, failures, not formatted
    INPUT = 2  # unusable input
    INTERNAL = 3  # a bug in macoplanner: no answer is given


class UsageError(UnusableInput):
    """A mistake on the command line that no file position describes (`error: ...`)."""


def add_now(p: argparse.ArgumentParser) -> None:
    """`--now SECONDS`: the reference time of a device memory that gives no `now` of its own
    (staleness never falls back to the machine's clock)."""
    p.add_argument("--now", type=finite_number, metavar="SECONDS",
                   help="the time readings of a device memory are judged against, on the clock "
                   "of its timestamps (when the memory gives no 'now')")


def finite_number(text: str) -> float:
    """An option's number; `nan` and `inf`, which `float` reads, are usage errors."""
    import math

    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return v


def add_format(p: argparse.ArgumentParser, choices: Sequence[str] = HUMAN_JSON, *,
               default: str | None = None, what: str = "output") -> None:
    """The verb's `--format` option (the first choice is the default unless named)."""
    default = default or choices[0]
    p.add_argument("--format", choices=tuple(choices), default=default,
                   help=f"{what} format (default: {default})")


def report_unusable(e: UnusableInput, fmt: str) -> None:
    """Diagnostics for people on stderr; with a machine format, the same on stdout."""
    diags = e.diagnostics
    sys.stderr.write((render_human(diags, e.sources) if diags else f"error: {e}") + "\n")
    if diags and fmt == "json":
        sys.stdout.write(render_json(diags))
    elif diags and fmt == "sarif":
        sys.stdout.write(render_sarif(diags))


def report_internal(e: BaseException) -> None:
    import traceback

    print(f"internal error: {type(e).__name__}: {e}", file=sys.stderr)
    print("this is a bug in macoplanner, not a verdict: the plan is NOT accepted and nothing "
          "is verified; details follow", file=sys.stderr)
    traceback.print_exc(file=sys.stderr)


def run_verb(args: argparse.Namespace) -> int:
    """Run the parsed verb and map what it raises to an exit code (see the module doc)."""
    try:
        return int(args.func(args))
    except UnusableInput as e:
        report_unusable(e, getattr(args, "format", "human"))
        return ExitCode.INPUT
    except KeyboardInterrupt:
        return INTERRUPTED
    except BrokenPipeError:
        return ExitCode.OK
    except Exception as e:  # a bug: exit 3, never a verdict
        report_internal(e)
        return ExitCode.INTERNAL


def compiled_devices(paths: Sequence[str], selected: Sequence[str] | None) -> Iterator[Any]:
    """(device IR, compiled device) for each device of the specs at `paths`, or of those named
    in `selected`; a spec that cannot be loaded or compiled, or a name the specs lack, is
    unusable input."""
    from macoplanner.compiler.semantics.cache import UnknownDevice
    from macoplanner.compiler.semantics.compiled import CompileError, compile_device
    from macoplanner.grammar.diagnostics import SpecError
    from macoplanner.grammar.loader import load_spec

    result = load_spec(list(paths))
    if not result.ok:
        raise result.error()
    names = [d.name for d in result.spec.devices]
    for n in selected or ():
        if n not in names:
            raise UnknownDevice(n, names, list(paths))
    for device in result.spec.devices:
        if selected and device.name not in selected:
            continue
        try:
            yield device, compile_device(device)
        except CompileError as e:
            raise SpecError(e.diagnostics, result.sources()) from None
