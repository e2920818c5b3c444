"""What one planning run works on: the device's IR, its verifier, and x0 = Abs(m_t).

The IR feeds retrieval, procedures and prompts; the compiled device (from the checker's
on-disk cache) verifies. Both come from the same spec files, and the state document is
abstracted once by the checker's Abs(), so gating, procedure instantiation, the goal test and
verification all read the very same x0. Loaded specs are memoized per process (keyed by the
files' paths, sizes and mtimes), so in-process callers such as tests pay the parse once.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from macoplanner.ir_schema import model as M

_IR_MEMO: dict[tuple[Any, ...], Any] = {}


def _fingerprint(paths: Sequence[str]) -> tuple[Any, ...]:
    from macoplanner.grammar.loader import spec_files

    files, _ = spec_files(paths)
    out = []
    for f in files:
        try:
            st = Path(f).stat()
            out.append((str(Path(f).resolve()), st.st_size, st.st_mtime_ns))
        except OSError:
            out.append((f, None, None))
    return tuple(out)


def load_ir(paths: Sequence[str]) -> Any:
    """The `LoadResult` of the spec files/folders (memoized while the files are unchanged)."""
    from macoplanner.grammar.loader import load_spec

    key = (tuple(paths), _fingerprint(paths))
    hit = _IR_MEMO.get(key)
    if hit is None:
        hit = load_spec(list(paths))
        if hit.ok:
            _IR_MEMO.clear()
            _IR_MEMO[key] = hit
    return hit


def state_keys(doc: Any) -> set[str]:
    """The names a state document mentions (flat, `{"state": ...}` or device memory)."""
    if not isinstance(doc, Mapping):
        return set()
    from macoplanner.compiler.semantics.abstraction import document_kind

    kind = document_kind(doc)
    if kind == "wrapped":
        return set(doc["state"])
    if kind == "memory":
        keys: set[str] = set()
        for section in ("control_states", "parameters"):
            if isinstance(doc.get(section), Mapping):
                keys |= set(doc[section])
        return keys
    return set(doc)


def infer_device(spec: M.Spec, doc: Any) -> str | None:
    """The one device every name of the state document belongs to, if exactly one."""
    if len(spec.devices) == 1:
        return spec.devices[0].name
    if isinstance(doc, Mapping) and isinstance(doc.get("device"), str):
        return doc["device"]
    keys = state_keys(doc)
    if not keys:
        return None
    from macoplanner.compiler.symbols import implicit_states

    fits = []
    for d in spec.devices:
        names = {s.name for s in (*d.states, *implicit_states(d))}
        names |= {c.name for c in d.controls} | {p.name for p in d.parameters}
        if keys <= names:
            fits.append(d.name)
    return fits[0] if len(fits) == 1 else None


@dataclass
class Session:
    """One device, one state: everything the loop, the proposers and the report share."""

    ir: M.Device
    verifier: Any  # checker.verify.Verifier
    x0: Any  # checker.abstraction.Abstract
    document: Any  # the state document as given (None: spec defaults)
    base_state: Mapping[str, Any]  # a task's initial_state, under the document

    @property
    def linked(self) -> Any:
        return self.verifier.linked

    @property
    def device(self) -> str:
        return self.ir.name

    def holds(self) -> Any:
        """`holds(expr)` over x0, for gating (the checker's evaluator)."""
        from macoplanner.planner_bridge.retrieval.state_holds import checker_holds

        return checker_holds(self.linked, list(self.x0.values))

    def state_values(self) -> dict[str, Any]:
        """Every state variable of x0 (unknown values as None)."""
        from macoplanner.checker.verify import state_dict

        return state_dict(self.linked, list(self.x0.values))

    def given_state(self) -> dict[str, Any]:
        """The variables the document (or task) fixed, with known values: the plan's
        `initial_state`, and the m_t of the retrieval queries. Those an observation pinned
        (the engine RUNNING of a mode) are kept: the plan must start where it was checked."""
        from macoplanner.compiler.semantics.values import UNKNOWN

        slots = self.linked.cd.symbols.slots
        return {slots[i].name: self.x0.values[i]
                for i in sorted(self.x0.explicit | self.x0.fixed)
                if self.x0.values[i] is not UNKNOWN}

    def state_text(self) -> str:
        """The device status line of the prompts: every variable, unknown ones marked."""
        from macoplanner.compiler.semantics.values import UNKNOWN, value_text

        slots = self.linked.cd.symbols.slots
        parts = []
        for info, v in zip(slots, self.x0.values, strict=True):
            text = value_text(v, info.unit)
            if v is UNKNOWN and info.name in self.x0.reasons:
                text += f" ({self.x0.reasons[info.name]})"
            parts.append(f"{info.name}={text}")
        return ", ".join(parts)


def open_session(specs: Sequence[str], device: str | None, document: Any,
                 base_state: Mapping[str, Any] | None = None, *,
                 use_cache: bool = True, now: float | None = None) -> Session:
    """Load the specs, pick the device, abstract the state. Raises the checker's
    `SpecError` / `InputError` for unusable input, `UnknownDevice` for a wrong name."""
    from macoplanner.checker.verify import Verifier
    from macoplanner.compiler.semantics.abstraction import abstract
    from macoplanner.compiler.semantics.cache import UnknownDevice, load_devices

    result = load_ir(specs)
    if not result.ok:
        raise result.error()
    names = [d.name for d in result.spec.devices]
    name = device or infer_device(result.spec, document)
    if name is None:
        raise UnknownDevice("", names)
    ir = result.spec.device(name)
    if ir is None:
        raise UnknownDevice(name, names, specs)
    compiled = load_devices(list(specs), only=name, use_cache=use_cache)[name]
    verifier = Verifier(compiled)
    x0 = abstract(compiled, dict(base_state or {}), document, now=now)
    return Session(ir, verifier, x0, document, dict(base_state or {}))
