"""BDD managers for the LTLf engine, on `dd` (CUDD when its extension is built, else pure Python).

Two kinds of manager live here:

* the *guard* manager, one per process, whose variables are atom texts in the global atom order
  (`letters.rank`). Guards of every DFA are BDDs in it, so guards of different DFAs can be
  combined and compared directly; a BDD is canonical, so equal guards are equal objects.
* *workspaces* for translation: atom slots first, then the `last` flag, then closure variables.
  Creating a CUDD manager costs milliseconds, so one workspace is reused by successive
  translations (its variables are generic slots) and replaced only when a formula needs more
  atom slots than it has. Dynamic reordering is off because translation relies on every atom
  slot lying above `last` and the closure variables.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator
from typing import Any

try:  # pragma: no cover - depends on how dd was built
    from dd import cudd as _dd

    BACKEND = "cudd"
except ImportError:  # pragma: no cover
    from dd import autoref as _dd  # type: ignore[no-redef]

    BACKEND = "autoref"

Function = Any  # dd's Function type differs per backend; both share the operations we use
BDD = _dd.BDD


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """Pause Python's cyclic garbage collector around BDD work.

    dd.cudd wraps a fresh CUDD result in a Python object *before* taking a reference on it;
    if that allocation triggers a cyclic collection which frees another wrapper of the same
    node, CUDD counts the node dead and then sees it revived without reclaiming, and its next
    garbage collection aborts ("dead count != deleted"). Reference-count frees never happen in
    that window, so pausing the cyclic collector during our BDD operations (and not leaving
    BDDs in reference cycles) closes it. Re-entrant; restores the previous state.
    """
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def new_manager() -> Any:
    """A fresh manager with a fixed variable order."""
    b = _dd.BDD()
    if BACKEND == "cudd":
        b.configure(reordering=False)
    return b


def cofactors(u: Function) -> tuple[Function, Function]:
    """(low, high) cofactors of `u` w.r.t. its top variable, complement edges resolved."""
    lo, hi = u.low, u.high
    if u.negated:
        return ~lo, ~hi
    return lo, hi


def restrict(u: Function, care: Function) -> Function:
    """A function agreeing with `u` wherever `care` holds, usually smaller (Coudert-Madre);
    `u` itself where the backend lacks the operation."""
    if BACKEND == "cudd":
        return _dd.restrict(u, care)
    return u  # pragma: no cover


# ------------------------------------------------------------------ guard manager

_GUARD: Any = None


def guard_manager() -> Any:
    """The process-wide manager in which DFA guards are expressed (variables = atom texts)."""
    global _GUARD
    if _GUARD is None:
        _GUARD = new_manager()
    return _GUARD


def guard_var(text: str) -> Function:
    """The guard-manager variable of atom `text`, declared (at the bottom) on first use.

    Atoms are declared in the order `letters.rank` hands out, so the guard manager's variable
    order is the global atom order.
    """
    b = guard_manager()
    if text not in b.vars:
        b.declare(text)
    return b.var(text)


# ------------------------------------------------------------------ translation workspaces


class Workspace:
    """A manager laid out as atom slots `a0..a{k-1}`, then `last`, then closure vars `c0...`
    and scratch vars `z0...` (declared on demand, so these two may interleave)."""

    def __init__(self, atom_slots: int) -> None:
        self.bdd = new_manager()
        self.atom_slots = atom_slots
        self.bdd.declare(*(f"a{i}" for i in range(atom_slots)), "last")
        self.last_level = self.bdd.level_of_var("last")
        self.closure_vars = 0
        self.scratch_vars = 0
        self.true = self.bdd.true
        self.false = self.bdd.false
        self.last = self.bdd.var("last")

    def ensure_closure(self, n: int) -> None:
        if n > self.closure_vars:
            self.bdd.declare(*(f"c{i}" for i in range(self.closure_vars, n)))
            self.closure_vars = n

    def ensure_scratch(self, n: int) -> None:
        """Scratch variables `z0...` (at the bottom; a translation orders them as it likes)."""
        if n > self.scratch_vars:
            self.bdd.declare(*(f"z{i}" for i in range(self.scratch_vars, n)))
            self.scratch_vars = n


_WORKSPACE: Workspace | None = None


def workspace(atom_slots: int, closure_vars: int) -> Workspace:
    """A workspace with at least the given capacity (reused across translations)."""
    global _WORKSPACE
    if _WORKSPACE is None or _WORKSPACE.atom_slots < atom_slots:
        _WORKSPACE = Workspace(max(64, 2 * atom_slots))
    _WORKSPACE.ensure_closure(closure_vars)
    return _WORKSPACE
