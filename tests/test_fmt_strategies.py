"""The generated specs the fmt properties (and other test suites) rely on are well-formed:
every name resolves in the device's symbol table, with no duplicates."""

from __future__ import annotations

from typing import Any

from hypothesis import HealthCheck, given, settings

from macoplanner.compiler.symbols import SymbolTable
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import model as M
from strategies import KEYWORDS, devices, examples, manual_texts


def _walk(obj: Any):
    yield obj
    if isinstance(obj, tuple | list):
        for v in obj:
            yield from _walk(v)
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from _walk(v)
    elif hasattr(type(obj), "model_fields"):
        for name in type(obj).model_fields:
            yield from _walk(getattr(obj, name))


@settings(max_examples=examples(1_000),  # a generated device per example: ~5 ms
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(devices())
def test_generated_devices_only_use_declared_names(device: M.Device) -> None:
    table = SymbolTable.of(device)
    assert not table.duplicates
    assert not set(table.symbols) & KEYWORDS
    known = set(table.symbols) | table.values | {"ON", "OFF"}
    controls = {c.name for c in device.controls}
    states = {s.name for s in device.states}
    for node in _walk(device):
        if isinstance(node, X.Ref):
            assert node.name in known, node.name
        elif isinstance(node, X.TargetName):
            assert node.name in controls, node.name
        elif isinstance(node, M.ActionCall) and node.target is not None:
            assert node.target in controls, node.target
        elif isinstance(node, M.Control):
            assert {node.bind, node.shows} - {None} <= states
        elif isinstance(node, M.Branch) and node.kind == "run":
            assert table.get(node.procedure).kind == "procedure"
    for r in device.relations:
        assert r.source in table.symbols and r.target in table.symbols
    for t in device.tests:
        assert t.run is None or table.get(t.run).kind == "procedure"
        assert all(table.get(v.rule).kind in ("rule", "safety", "fsm") for v in t.expected)
    texts = manual_texts(device)
    for node in _walk(device):
        if isinstance(node, M.Provenance) and node.quote:
            manual = next(m for m in device.manuals if m.alias == node.manual)
            lines = texts[manual.path].split("\n")[node.lines[0] - 1:node.lines[1]]
            assert " ".join(node.quote.split()) in " ".join(" ".join(lines).split())
