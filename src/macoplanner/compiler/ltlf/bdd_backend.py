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
import sys
from collections.abc import Iterator
from typing import Any


def _import_dd() -> tuple[Any, str]:
    """`dd.cudd` (else the pure-Python `dd.autoref`), loaded without networkx.

    dd imports networkx at import time only for plotting helpers we never call, and that
    import is most of this engine's start-up (~0.15 s of ~0.25 s). Unless networkx is already
    loaded, it is hidden while dd loads (a `None` module entry makes `import networkx` fail,
    which dd tolerates) and unhidden right after, so later imports of networkx work."""
    hide = "networkx" not in sys.modules
    if hide:
        sys.modules["networkx"] = None  # type: ignore[assignment]
    try:
        try:
            from dd import cudd

            return cudd, "cudd"
        except ImportError:  # pragma: no cover - depends on how dd was built
            from dd import autoref

            return autoref, "autoref"
    finally:
        if hide and "networkx" in sys.modules and sys.modules["networkx"] is None:
            del sys.modules["networkx"]


_dd, BACKEND = _import_dd()
#: Initial computed-table slots of a CUDD manager.
_INITIAL_CACHE = 1 << 12
#: What CUDD sizes its tables for (bytes); they grow past it. 1 GiB, dd's default, costs ~7 ms.
_MEMORY_ESTIMATE = 1 << 26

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
    if BACKEND != "cudd":  # pragma: no cover
        return _dd.BDD()
    # CUDD's default 2^18-slot computed table takes ~13 ms to allocate; it grows on demand
    b = _dd.BDD(memory_estimate=_MEMORY_ESTIMATE, initial_cache_size=_INITIAL_CACHE)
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
#: Atoms ranked before the guard manager was first needed, in rank order.
_PENDING: list[str] = []


def guard_manager() -> Any:
    """The process-wide manager in which DFA guards are expressed (variables = atom texts).

    Created on first use: translating and running DFAs never need it, only guards do."""
    global _GUARD
    if _GUARD is None:
        b = new_manager()
        if _PENDING:
            b.declare(*_PENDING)
            _PENDING.clear()
        _GUARD = b
    return _GUARD


def declare_atom(text: str) -> None:
    """Give `text` the next guard-manager level (`letters.rank` calls this in rank order, so
    the manager's variable order is the global atom order); deferred while there is none."""
    if _GUARD is None:
        _PENDING.append(text)
    elif text not in _GUARD.vars:
        _GUARD.declare(text)


def guard_var(text: str) -> Function:
    """The guard-manager variable of atom `text` (declared at the bottom if never ranked)."""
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
