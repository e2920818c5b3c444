"""MONA as an independent reference for future-only LTLf (tests and benchmarks only).

ltlf2dfa (extra `ltl-ref`) encodes an LTLf formula as a WS1S program; Debian's `mona` turns it
into a minimal DFA. We call `mona` ourselves (ltlf2dfa's own driver writes to a fixed file in its
package directory, which is unsafe for parallel runs, and parses the output through sympy) and
read its automaton directly.

MONA's convention: state 0 reads one extra leading letter that is not part of the trace (the
WS1S position before the first), so a trace is run from the state that 0 leads to. We call that
state `start`; `trace_states` counts the states reachable from it, which is the number to compare
with our DFA (MONA fixes the empty word's acceptance at `start` one way, we pick whichever is
smaller, so ours is never larger and at most one smaller).
"""

from __future__ import annotations

import functools
import os
import re
import shutil
import subprocess
import tempfile
import time
from collections import deque
from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from typing import Any

from macoplanner.ir_schema import ltlf as ast
from macoplanner.ir_schema.ltlf import Formula


def available() -> bool:
    return shutil.which("mona") is not None


def to_ltlf2dfa(f: Formula, names: dict[str, str]) -> str:
    """`f` in ltlf2dfa's syntax, fully parenthesised. Atoms are renamed through `names`
    (ltlf2dfa wants `[a-z][a-z0-9_]*`); `W` is expanded as `(a U b) | G a`."""
    match f:
        case ast.Top():
            return "true"
        case ast.Bottom():
            return "false"
        case ast.Atom(text=t):
            return names.setdefault(t, f"p{len(names)}")
        case ast.Not(a=a):
            return f"!({to_ltlf2dfa(a, names)})"
        case ast.Next(a=a):
            return f"X({to_ltlf2dfa(a, names)})"
        case ast.WeakNext(a=a):
            return f"WX({to_ltlf2dfa(a, names)})"
        case ast.Eventually(a=a):
            return f"F({to_ltlf2dfa(a, names)})"
        case ast.Always(a=a):
            return f"G({to_ltlf2dfa(a, names)})"
        case ast.WeakUntil(a=a, b=b):
            x, y = to_ltlf2dfa(a, names), to_ltlf2dfa(b, names)
            return f"(({x}) U ({y})) | G({x})"
    ops = {ast.And: "&", ast.Or: "|", ast.Implies: "->", ast.Iff: "<->", ast.Until: "U",
           ast.Release: "R"}
    op = ops.get(type(f))
    if op is None:
        raise ValueError(f"ltlf2dfa's LTLf has no {type(f).__name__} (future-only)")
    assert isinstance(f, ast.Binary)
    return f"({to_ltlf2dfa(f.a, names)}) {op} ({to_ltlf2dfa(f.b, names)})"


@dataclass
class MonaDFA:
    """MONA's automaton, runnable on letters of our atom texts."""

    variables: list[str]                      # MONA's free variables, in its bit order
    atom_of: dict[str, str]                   # MONA variable -> our atom text
    initial: int
    accepting: frozenset[int]
    transitions: dict[int, list[tuple[str, int]]]   # state -> [(bit pattern, target)]
    num_states: int
    seconds: float                            # wall time of the mona process
    _dead: frozenset[int] = field(default=frozenset())

    def __post_init__(self) -> None:
        pred: dict[int, set[int]] = {}
        for s, outs in self.transitions.items():
            for _, t in outs:
                pred.setdefault(t, set()).add(s)
        alive = set(self.accepting)
        q = deque(alive)
        while q:
            t = q.popleft()
            for s in pred.get(t, ()):
                if s not in alive:
                    alive.add(s)
                    q.append(s)
        self._dead = frozenset(s for s in range(self.num_states) if s not in alive)

    def _step_bits(self, state: int, bits: str) -> int:
        for pattern, target in self.transitions[state]:
            if all(p in ("X", b) for p, b in zip(pattern, bits, strict=True)):
                return target
        raise AssertionError(f"MONA automaton incomplete at state {state} on {bits}")

    def step(self, state: int, letter: Collection[str]) -> int:
        bits = "".join("1" if self.atom_of[v] in letter else "0" for v in self.variables)
        return self._step_bits(state, bits)

    @property
    def start(self) -> int:
        """The state the trace's first letter is read from (after MONA's leading letter)."""
        return self._step_bits(self.initial, "0" * len(self.variables))

    def accepts(self, trace: Sequence[Collection[str]]) -> bool:
        s = self.start
        for letter in trace:
            s = self.step(s, letter)
        return s in self.accepting

    def is_dead(self, state: int) -> bool:
        return state in self._dead

    def run(self, trace: Sequence[Collection[str]]) -> list[int]:
        s, out = self.start, []
        for letter in trace:
            s = self.step(s, letter)
            out.append(s)
        return out

    @property
    def trace_states(self) -> int:
        """States reachable from `start`: MONA's automaton for traces."""
        seen = {self.start}
        q = deque(seen)
        while q:
            for _, t in self.transitions[q.popleft()]:
                if t not in seen:
                    seen.add(t)
                    q.append(t)
        return len(seen)


@functools.cache
def _ltlf2dfa_parser() -> Any:
    from ltlf2dfa.parser.ltlf import LTLfParser

    return LTLfParser()  # builds lark tables: once per process


def mona_program(f: Formula) -> tuple[str, dict[str, str]]:
    """The WS1S program ltlf2dfa writes for `f`, and our-atom -> ltlf2dfa-name map."""
    from ltlf2dfa.base import MonaProgram

    names: dict[str, str] = {}
    text = to_ltlf2dfa(f, names)
    return MonaProgram(_ltlf2dfa_parser()(text)).mona_program(), names


def compile_with_mona(f: Formula, timeout: float = 120.0) -> MonaDFA:
    """Run MONA on `f` (future-only). `seconds` times the mona process alone."""
    program, names = mona_program(f)
    fd, path = tempfile.mkstemp(suffix=".mona", prefix="ltlf_")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(program)
        t = time.perf_counter()
        proc = subprocess.run(["mona", "-q", "-u", "-w", path], capture_output=True, text=True,
                              timeout=timeout, check=False)
        seconds = time.perf_counter() - t
    finally:
        os.unlink(path)
    return parse_mona_output(proc.stdout, {v.upper(): k for k, v in names.items()}, seconds)


_STATE = re.compile(r"^State (\d+): ([01X]*) -> state (\d+)$")


def parse_mona_output(out: str, atom_of: dict[str, str], seconds: float) -> MonaDFA:
    variables: list[str] = []
    initial = 0
    accepting: frozenset[int] = frozenset()
    transitions: dict[int, list[tuple[str, int]]] = {}
    num_states = 0
    for line in out.splitlines():
        line = line.strip()
        if line.startswith("DFA for formula with free variables:"):
            variables = line.split(":", 1)[1].split()
        elif line.startswith("Initial state:"):
            initial = int(line.split(":", 1)[1])
        elif line.startswith("Accepting states:"):
            accepting = frozenset(int(x) for x in line.split(":", 1)[1].split())
        elif line.startswith("Automaton has"):
            num_states = int(line.split()[2])
        else:
            m = _STATE.match(line)
            if m:
                transitions.setdefault(int(m[1]), []).append((m[2], int(m[3])))
    if not transitions:
        raise RuntimeError(f"could not read MONA's automaton:\n{out[:2000]}")
    return MonaDFA(variables, atom_of, initial, accepting, transitions, num_states, seconds)
