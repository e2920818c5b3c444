"""Specs → the compiled device the PDDL is derived from, plus the panel geometry it needs.

The compiled device comes from the checker's on-disk cache (`checker.cache.load_devices`), so
the semantics is the verifier's and a warm start parses nothing. The IR is parsed only where
the compiled model lacks something the action alphabet needs: the rotation range of a control
whose rules accept any twist (`rotate(ESTOP, *)`) and that has no setting to take values from.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from macoplanner.compiler.semantics.linked import LinkedDevice


@dataclass
class DeviceHandle:
    linked: LinkedDevice
    specs: list[str]
    extra_values: dict[str, list[float]] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.linked.cd.name


def load_device(specs: list[str] | str, device: str, *, use_cache: bool = True
                ) -> DeviceHandle:
    """Raises the checker's `SpecError` / `UnknownDevice` for unusable specs."""
    from macoplanner.compiler.pddl.grounding import needs_rotation_values
    from macoplanner.compiler.semantics.cache import load_devices

    paths = [specs] if isinstance(specs, str | Path) else list(specs)
    cd = load_devices([str(p) for p in paths], only=device, use_cache=use_cache)[device]
    handle = DeviceHandle(LinkedDevice(cd), [str(p) for p in paths])
    need = needs_rotation_values(cd)
    if need:
        handle.extra_values = _rotation_ends(handle.specs, device, need, cd)
    return handle


def _rotation_ends(specs: list[str], device: str, controls: list[str], cd: object
                   ) -> dict[str, list[float]]:
    """The end of each control's rotation range (the full twist), in its rotation unit."""
    from macoplanner.grammar.loader import load_spec

    res = load_spec(specs)
    dev = res.spec.device(device) if res.ok else None
    out: dict[str, list[float]] = {}
    if dev is None:
        return out
    for name in controls:
        c = dev.control(name)
        if c is not None and c.geometry.rotation is not None:
            out[name] = [float(max(c.geometry.rotation))]
    return out
