"""`ir_schema.walk.nodes` reaches every node, the typed atoms of rule formulas included."""

from __future__ import annotations

from pathlib import Path

from macoplanner.grammar.loader import load_spec
from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema.walk import nodes


def test_nodes_reach_quantities_inside_rule_formulas(tmp_path: Path) -> None:
    spec = tmp_path / "d.maco"
    spec.write_text("device d {\n  state t: number degC [0, 100] = 20 degC\n"
                    "  state on: bool = false\n"
                    "  rule hot = G(on -> t < 80 degF)\n}\n")
    result = load_spec([str(spec)])
    assert result.ok, [d.message for d in result.diagnostics]
    device = result.spec.devices[0]
    units = {o.unit for o in nodes(device) if isinstance(o, X.Quantity)}
    assert units == {"degC", "degF"}  # degF is written only inside the rule's formula
