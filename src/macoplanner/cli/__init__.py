"""The `macoplanner` command: one entry point, one verb per job.

Exit codes (`common.ExitCode`): 0 success, 1 the answer is no, 2 unusable input, 3 internal
error; `common.run_verb` is the one place that maps errors to them. Verbs import their
machinery lazily so that `lint`, `fmt`, `check` and `test` start fast and never load torch,
mujoco or open3d.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

from macoplanner.cli.common import WITH_SARIF, ExitCode, UsageError, add_format, run_verb


def _lint(args: argparse.Namespace) -> int:
    from macoplanner.cli.lint import run_lint

    return run_lint(args)


def _fmt(args: argparse.Namespace) -> int:
    from macoplanner.cli.fmt import run_fmt

    return run_fmt(args)


def _lint_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("paths", nargs="*", metavar="PATH")
    add_format(p, WITH_SARIF)
    p.add_argument("--fail-level", choices=("error", "warning"), default="error",
                   help="lowest severity that makes the exit code 1 (default: error)")
    p.add_argument("--summary", action="store_true", help="print the inventory of each device")
    audit = p.add_mutually_exclusive_group()
    audit.add_argument("--audit", action="store_true",
                       help="print the coverage of each manual by the spec (every safety-relevant "
                            "statement neither cited nor waived is W070 in any case)")
    audit.add_argument("--no-audit", action="store_true",
                       help="leave the manual audit (W070) out, e.g. while a spec is written")
    p.add_argument("--explain", metavar="CODE", help="explain a diagnostic code and exit")
    p.add_argument("--no-semantic", action="store_true",
                   help="skip the semantic checks (automata, z3, procedure replay)")
    p.set_defaults(func=_lint)


def _fmt_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("paths", nargs="+", metavar="PATH")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="exit 1 if a file is not formatted")
    mode.add_argument("--diff", action="store_true", help="print a unified diff")
    mode.add_argument("--write", action="store_true", help="rewrite files in place (atomic)")
    add_format(p, what="report")
    p.set_defaults(func=_fmt)


# verb -> (module that defines `add_arguments(parser)` and `run(args)`, or a local
# argument builder; help). Only the invoked verb's module is imported, so `--help` and the
# light verbs never pay for the heavy ones.
VERBS: dict[str, tuple[str | Callable[[argparse.ArgumentParser], None], str]] = {
    "lint": (_lint_arguments, "parse spec files and run all static and semantic checks"),
    "fmt": (_fmt_arguments, "canonical formatting of spec files"),
    "test": ("macoplanner.cli.test", "run the tests written inside spec files"),
    "check": ("macoplanner.cli.check", "verify a plan against the specs"),
    "ltl": ("macoplanner.cli.ltl", "the LTLf engine: DFAs, trace checks, sat, equiv"),
    "export": ("macoplanner.cli.export", "export the PDDL domain and problem"),
    "reach": ("macoplanner.cli.reach", "Fast Downward reachability diagnosis"),
    "plan": ("macoplanner.cli.plan", "propose, verify and repair a plan"),
    "fuzz": ("macoplanner.cli.fuzz", "differential fuzzing of the verifier"),
}


def _invoked_verb(argv: Sequence[str]) -> str | None:
    return next((a for a in argv if not a.startswith("-")), None)


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The argument parser; the arguments of `argv`'s verb are the only ones loaded."""
    from macoplanner import __version__

    parser = argparse.ArgumentParser(
        prog="macoplanner",
        description="Compile equipment manuals into specs, verify robot plans against them.",
    )
    parser.add_argument("--version", action="version", version=f"macoplanner {__version__}")
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    wanted = _invoked_verb(argv)
    for verb, (source, helptext) in VERBS.items():
        p = sub.add_parser(verb, help=helptext, description=helptext)
        if verb != wanted:
            continue
        if callable(source):
            source(p)
            continue
        import importlib

        try:
            mod = importlib.import_module(source)
        except ModuleNotFoundError as e:
            if e.name is None or not source.startswith(e.name):
                raise
            p.set_defaults(func=lambda _a, v=verb: _unavailable(v))
            continue
        mod.add_arguments(p)
        p.set_defaults(func=getattr(p, "_defaults", {}).get("func") or mod.run)
    return parser


def _unavailable(verb: str) -> NoReturn:
    raise UsageError(f"the '{verb}' verb is not part of this installation")


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse: usage errors exit 2, --help exits 0
        return int(e.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return ExitCode.INPUT
    return run_verb(args)


if __name__ == "__main__":
    sys.exit(main())
