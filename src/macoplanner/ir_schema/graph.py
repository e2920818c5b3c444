"""The relation graph G = (V, E) of a device as a networkx MultiDiGraph.

V: controls, procedures, procedure steps (`PROC#i`), parameters, state variables and modes,
each with a `type` attribute. E: the declared `relation`s plus the edges the IR implies, so
retrieval and diagnosis can walk from a step to the control it touches, from a parameter to
what it constrains, from an LED to what it shows. Every edge has `relation`, `category`
(spatial | affiliation | dependency), `provenance` (the declared relation's, else None) and
`derived`. Edges are keyed by relation, so a declared relation that repeats a derived one is
one edge (kept as declared, with its provenance).

networkx is imported inside `relation_graph` only: lint and check never pay for it.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from macoplanner.ir_schema import expr as X
from macoplanner.ir_schema import kinds as K
from macoplanner.ir_schema import model as M

if TYPE_CHECKING:
    import networkx as nx

CATEGORIES: dict[str, str] = {
    **{r: "spatial" for r in M.SPATIAL_RELATIONS},
    **{r: "affiliation" for r in M.AFFILIATION_RELATIONS},
    **{r: "dependency" for r in M.DEPENDENCY_RELATIONS},
    "depends_on": "dependency",
}


def step_node(procedure: str, index: int) -> str:
    """The node name of step `index` of a procedure: `TG_03#2`."""
    return f"{procedure}#{index}"


def _names_in(e: X.Expr, domains: dict[str, tuple[str, ...]]) -> Iterator[str]:
    """The names a condition reads (not the enum values or positions it compares with)."""
    for atom in X.atoms_of(e):
        if isinstance(atom, X.Ref):
            yield atom.name
        elif isinstance(atom, X.Cmp):
            sides = (atom.left, atom.right)
            for this, other in (sides, sides[::-1]):
                if not isinstance(this, X.Ref):
                    continue
                if isinstance(other, X.Ref) and this.name in domains.get(other.name, ()):
                    continue  # `engine == RUNNING`: RUNNING is a value of engine
                yield this.name


def _domains(device: M.Device) -> dict[str, tuple[str, ...]]:
    values: dict[str, tuple[str, ...]] = {s.name: s.values for s in device.states}
    for c in device.controls:
        values[c.name] = ("ON", "OFF") if K.of(c.kind).lamp else c.positions
    return values


def relation_graph(device: M.Device) -> nx.MultiDiGraph:
    """G of one device: typed nodes, declared and derived edges (see the module docstring)."""
    import networkx as nx

    g = nx.MultiDiGraph(device=device.name)
    domains = _domains(device)

    def node(name: str, type_: str, item: M.Item | None = None, **attrs: object) -> None:
        if name not in g:
            g.add_node(name, type=type_, provenance=item.provenance if item else None, **attrs)

    def edge(src: str, dst: str, relation: str, provenance: M.Provenance | None = None,
             derived: bool = True) -> None:
        for end in (src, dst):
            node(end, "unknown")
        g.add_edge(src, dst, key=relation, relation=relation,
                   category=CATEGORIES.get(relation), provenance=provenance, derived=derived)

    def reads(src: str, e: X.Expr | None, relation: str) -> None:
        if e is None:
            return
        for name in dict.fromkeys(_names_in(e, domains)):
            if name in g and name != src:
                edge(src, name, relation)

    for s in device.states:
        node(s.name, "state", s)
    for c in device.controls:
        node(c.name, "control", c, kind=c.kind)
    for m in device.modes:
        node(m.name, "mode", m)
    for p in device.parameters:
        node(p.name, "parameter", p)
    for proc in device.procedures:
        node(proc.name, "procedure", proc)
        for s in proc.steps:
            node(step_node(proc.name, s.index), "step", s, procedure=proc.name, index=s.index)

    for c in device.controls:
        if c.bind:
            edge(c.name, c.bind, "sets")
        if c.shows:
            edge(c.name, c.shows, "monitors")
        if K.of(c.kind).lamp:
            reads(c.name, c.lit, "indicates")
    for m in device.modes:
        reads(m.name, m.predicate, "depends_on")
    for p in device.parameters:
        if p.applies_to:
            edge(p.name, p.applies_to, "constrains")
    for proc in device.procedures:
        for s in proc.steps:
            name = step_node(proc.name, s.index)
            edge(name, proc.name, "part_of")
            if s.action.target:
                edge(name, s.action.target, "uses")
    for r in device.relations:
        edge(r.source, r.target, r.relation, r.provenance, derived=False)
    return g
