"""The relation graph G: typed nodes, declared relations and the edges the IR implies."""

from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings

from macoplanner.grammar.loader import load_spec
from macoplanner.ir_schema import model as M
from macoplanner.ir_schema.graph import CATEGORIES, relation_graph, step_node
from strategies import devices, examples

EXAMPLE = Path(__file__).resolve().parent / "specs" / "example.maco"


def _edges(g, relation: str) -> set[tuple[str, str]]:
    return {(u, v) for u, v, k in g.edges(keys=True) if k == relation}


def test_the_example_graph() -> None:
    device = load_spec([EXAMPLE]).spec.devices[0]
    g = relation_graph(device)
    types = {n: d["type"] for n, d in g.nodes(data=True)}
    assert types == {
        "engine": "state", "load": "state", "voltage_ok": "state", "unloaded_run_s": "state",
        "ON_BUTTON": "control", "LOAD_SWITCH": "control", "LED_ON": "control",
        "OFF_MODE": "mode", "NO_LOAD": "mode", "WITH_LOAD": "mode",
        "cooldown": "parameter", "TP_01": "procedure",
        "TP_01#1": "step", "TP_01#2": "step", "TP_01#3": "step", "TP_01#4": "step",
    }
    assert g.nodes["LED_ON"]["kind"] == "led"
    assert g.nodes["TP_01#3"]["procedure"] == "TP_01" and g.nodes["TP_01#3"]["index"] == 3
    assert _edges(g, "uses") == {("TP_01#1", "ON_BUTTON"), ("TP_01#3", "LOAD_SWITCH")}
    assert _edges(g, "part_of") == {(f"TP_01#{i}", "TP_01") for i in range(1, 5)}
    assert _edges(g, "sets") == {("LOAD_SWITCH", "load")}
    assert _edges(g, "indicates") == {("LED_ON", "engine")}  # not the value RUNNING
    assert _edges(g, "constrains") == {("cooldown", "unloaded_run_s")}
    assert _edges(g, "depends_on") == {("OFF_MODE", "engine"), ("NO_LOAD", "engine"),
                                       ("NO_LOAD", "load"), ("WITH_LOAD", "engine"),
                                       ("WITH_LOAD", "load")}
    declared = g.edges["ON_BUTTON", "LOAD_SWITCH", "left_of"]
    assert declared["category"] == "spatial" and not declared["derived"]
    assert declared["provenance"].lines == (8, 9)
    derived = g.edges["TP_01#1", "ON_BUTTON", "uses"]
    assert derived == {"relation": "uses", "category": "dependency", "provenance": None,
                       "derived": True}


def test_a_declared_relation_repeating_a_derived_one_is_one_declared_edge() -> None:
    prov = M.Provenance(manual="m", file="m.md", lines=(3, 3))
    device = M.Device(
        name="d", states=(M.StateVar(name="v", type="bool"),),
        controls=(M.Control(name="S", kind="switch", positions=("A", "B"), bind="v"),),
        relations=(M.Relation(source="S", relation="sets", target="v", provenance=prov),
                   M.Relation(source="S", relation="near", target="GHOST")),
    )
    g = relation_graph(device)
    assert g.number_of_edges("S", "v") == 1
    assert g.edges["S", "v", "sets"]["provenance"] == prov
    assert not g.edges["S", "v", "sets"]["derived"]
    assert g.nodes["GHOST"]["type"] == "unknown"  # lint reports it; the graph still shows it


def test_displays_monitor_and_steps_without_targets_use_nothing() -> None:
    device = M.Device(
        name="d", states=(M.StateVar(name="t", type="number", unit="degC"),),
        controls=(M.Control(name="T", kind="display", shows="t"),),
        procedures=(M.Procedure(name="P", title="p", steps=(
            M.ProcStep(index=1, action=M.ActionCall(primitive="wait", seconds=None)),)),),
    )
    g = relation_graph(device)
    assert _edges(g, "monitors") == {("T", "t")}
    assert _edges(g, "uses") == set()
    assert step_node("P", 1) in g


@settings(max_examples=examples(1_000),  # a generated device per example: ~6 ms
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(devices())
def test_every_item_and_relation_is_in_the_graph(device: M.Device) -> None:
    g = relation_graph(device)
    for kind, items in (("state", device.states), ("mode", device.modes),
                        ("parameter", device.parameters), ("procedure", device.procedures)):
        for item in items:
            assert g.nodes[item.name]["type"] == kind
    for c in device.controls:
        assert g.nodes[c.name]["type"] == "control"
    for p in device.procedures:
        for s in p.steps:
            assert g.has_edge(step_node(p.name, s.index), p.name, key="part_of")
            if s.action.target:
                assert g.has_edge(step_node(p.name, s.index), s.action.target, key="uses")
    for r in device.relations:
        assert g.has_edge(r.source, r.target, key=r.relation)
        assert g.edges[r.source, r.target, r.relation]["derived"] is False
    for _, _, data in g.edges(data=True):
        assert data["category"] == CATEGORIES[data["relation"]]
        assert data["category"] in ("spatial", "affiliation", "dependency")
