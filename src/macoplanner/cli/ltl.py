"""`macoplanner ltl ...`: the LTLf engine on its own.

    ltl dfa FORMULA [--format dot|json|hoa]      the minimal DFA
    ltl check FORMULA --traces FILE.jsonl        one verdict per trace, as JSON lines
    ltl sat FORMULA                              satisfiable? with a shortest witness
    ltl equiv F1 F2                              equivalent? else a distinguishing trace

Exit codes: 0 yes / all accepted, 1 no, 2 unusable input (syntax errors and bad trace files are
reported as `file:line:col: error[E0xx]: message` with the source line and a caret).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any, TextIO

from macoplanner.cli.common import ExitCode, UsageError, add_format
from macoplanner.grammar.diagnostics import Diagnostic, UnusableInput, json_text


def _unusable(d: Diagnostic, text: str) -> UnusableInput:
    return UnusableInput(diagnostics=[d], sources={d.file: text})


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the `ltl` verb and its sub-verbs on an argparse subparsers object."""
    p = subparsers.add_parser("ltl", help="the LTLf engine: DFAs, trace checks, sat, equivalence",
                              description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_arguments(p)
    return p


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The `ltl` sub-verbs, on the verb's own parser (the CLI builds only the invoked verb)."""
    p.description = __doc__
    p.formatter_class = argparse.RawTextHelpFormatter
    sub = p.add_subparsers(dest="ltl_verb", metavar="SUBVERB")
    d = sub.add_parser("dfa", help="print the minimal DFA of a formula")
    d.add_argument("formula", metavar="FORMULA")
    add_format(d, ("dot", "json", "hoa"))
    c = sub.add_parser("check", help="check traces (JSON lines) against a formula")
    c.add_argument("formula", metavar="FORMULA")
    c.add_argument("--traces", required=True, metavar="FILE.jsonl",
                   help="one trace per line: a JSON list of lists of the atoms true there "
                        "('-' reads standard input)")
    s = sub.add_parser("sat", help="is the formula satisfiable? print a shortest witness")
    s.add_argument("formula", metavar="FORMULA")
    e = sub.add_parser("equiv", help="are two formulas equivalent? else a distinguishing trace")
    e.add_argument("formula1", metavar="F1")
    e.add_argument("formula2", metavar="F2")
    p.set_defaults(func=run, _ltl_parser=p)


def run(args: argparse.Namespace) -> int:
    """Execute a parsed `ltl` command; returns the exit code."""
    verb = getattr(args, "ltl_verb", None)
    if verb is None:
        parser = getattr(args, "_ltl_parser", None)
        if parser is not None:
            parser.print_usage(sys.stderr)
        raise UsageError("ltl needs a sub-verb: dfa, check, sat or equiv")
    sub = {"dfa": _dfa, "check": _check, "sat": _sat, "equiv": _equiv}.get(verb)
    if sub is None:
        raise UsageError(f"unknown ltl sub-verb {verb!r}")
    return sub(args, sys.stdout)


# ------------------------------------------------------------------ helpers


def _formula(text: str, origin: str = "<formula>") -> Any:
    from macoplanner.grammar.ltlf import LtlfSyntaxError, parse_formula

    try:
        return parse_formula(text)
    except LtlfSyntaxError as e:
        raise _unusable(Diagnostic(origin, e.line, e.column, e.end_line, e.end_column, "error",
                                   "E001", e.message, e.help), text) from None


def _letters_json(trace: Sequence[frozenset[str]]) -> list[list[str]]:
    return [sorted(letter) for letter in trace]


def _dfa(args: argparse.Namespace, out: TextIO) -> int:
    from macoplanner.compiler.ltlf import export
    from macoplanner.compiler.ltlf.dfa import compile_dfa

    dfa = compile_dfa(_formula(args.formula))
    render = {"dot": export.to_dot, "json": export.to_json, "hoa": export.to_hoa}[args.format]
    text = render(dfa)
    out.write(text if text.endswith("\n") else text + "\n")
    return ExitCode.OK


def _sat(args: argparse.Namespace, out: TextIO) -> int:
    from macoplanner.compiler.ltlf.dfa import compile_dfa

    dfa = compile_dfa(_formula(args.formula))
    w = dfa.shortest_witness()
    out.write(json_text({"sat": w is not None,
                         "witness": _letters_json(w) if w is not None else None}, lines=True))
    return ExitCode.OK if w is not None else ExitCode.NO


def _equiv(args: argparse.Namespace, out: TextIO) -> int:
    from macoplanner.compiler.ltlf.dfa import compile_dfa, distinguishing_trace

    a = compile_dfa(_formula(args.formula1, "<formula1>"))
    b = compile_dfa(_formula(args.formula2, "<formula2>"))
    t = distinguishing_trace(a, b)
    if t is None:
        out.write(json_text({"equivalent": True}, lines=True))
        return ExitCode.OK
    out.write(json_text({"equivalent": False, "trace": _letters_json(t),
                         "accepted_by": "F1" if a.accepts(t) else "F2"}, lines=True))
    return ExitCode.NO


def _check(args: argparse.Namespace, out: TextIO) -> int:
    from macoplanner.compiler.ltlf.dfa import compile_dfa

    dfa = compile_dfa(_formula(args.formula))
    traces = _read_traces(args.traces)
    all_ok = True
    step = dfa.compiled_step()
    for trace in traces:
        s = dfa.initial
        ev: int | None = None
        for i, letter in enumerate(trace):
            s = step(s, letter)
            if dfa.is_dead(s):
                ev = i
                break
        accepted = ev is None and s in dfa.accepting
        if not accepted and ev is None:
            ev = len(trace) - 1
        all_ok = all_ok and accepted
        out.write(json_text({"accepted": accepted, "earliest_violation": ev}, lines=True))
    return ExitCode.OK if all_ok else ExitCode.NO


def _read_traces(path: str) -> list[list[frozenset[str]]]:
    """Parse a JSON-lines trace file; any problem is an `UnusableInput` pointing into it."""
    name = "<stdin>" if path == "-" else path
    try:
        if path == "-":
            text = sys.stdin.read()
        else:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
    except (OSError, UnicodeDecodeError) as e:
        reason = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
        raise _unusable(Diagnostic(name, 1, 1, 1, 1, "error", "E002",
                                   f"cannot read trace file: {reason}"), "") from None
    traces: list[list[frozenset[str]]] = []
    for n, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            value = json.loads(line)
        except json.JSONDecodeError as e:
            raise _unusable(Diagnostic(name, n, e.colno, n, e.colno + 1, "error", "E100",
                                       f"invalid JSON: {e.msg}"), text) from None
        problem = _trace_problem(value)
        if problem is not None:
            col = len(line) - len(line.lstrip()) + 1
            raise _unusable(Diagnostic(
                name, n, col, n, len(line.rstrip()) + 1, "error", "E101", problem,
                'a trace is a non-empty JSON list of lists of atom texts, e.g. '
                '[["press(OFF_BUTTON)"], []]'), text)
        traces.append([frozenset(pos) for pos in value])
    return traces


def _trace_problem(value: object) -> str | None:
    if not isinstance(value, list):
        return f"a trace must be a JSON list, not {type(value).__name__}"
    if not value:
        return "a trace must have at least one position (LTLf traces are non-empty)"
    for i, pos in enumerate(value):
        if not isinstance(pos, list) or not all(isinstance(a, str) for a in pos):
            return f"position {i} must be a list of atom texts (strings)"
    return None
