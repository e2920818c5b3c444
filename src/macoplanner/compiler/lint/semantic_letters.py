"""Letter consistency: which sets of atoms can really be true together at one trace position.

A DFA reads letters = sets of atom texts, and knows nothing of what the atoms mean: to the
automaton `load == ON` and `load == OFF` are independent, and so are `press(OFF_BUTTON)` and
`toggle(LOAD_SWITCH, ON)`. A position of a real trace is a typed state (the pre-action state)
plus at most one action, so lint judges rules over consistent letters only:

* the state atoms hold in some state of the declared types: the atoms are grouped into
  components that share state variables, and z3 enumerates each component's realizable truth
  assignments (modes and LEDs are already expanded into their predicates);
* the action atoms are matched by one action of the device's vocabulary (every press, every
  toggle position, rotate values that separate the numeric patterns, move_to, wait), or by
  none (a verify step, the terminal position).

The constraint is a BDD in the LTLf engine's guard manager (variables = atom texts), so it
conjoins directly with DFA guards.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from macoplanner.compiler.lint.semantic_z3 import StateSpace, all_valuations
from macoplanner.compiler.ltlf import bdd_backend, letters
from macoplanner.compiler.semantics import conditions as C
from macoplanner.compiler.semantics.compiled import CompiledDevice
from macoplanner.compiler.semantics.patterns import Action, match_bits


def vocabulary(cd: CompiledDevice) -> list[Action]:
    """One representative of every distinct kind of step the device accepts (no verify)."""
    sym = cd.symbols
    out: list[Action] = [Action("wait", seconds=1.0)]
    for c in sym.controls.values():
        out.append(Action("move_to", c.name))
        if "press" in c.actions:
            out.append(Action("press", c.name))
        positions = c.positions or (sym.slots[c.slot].values if c.slot is not None else ())
        if "toggle" in c.actions:
            out.extend(Action("toggle", c.name, p) for p in positions)
        if "rotate" in c.actions:
            if positions:
                out.extend(Action("rotate", c.name, p) for p in positions)
            else:
                out.extend(Action("rotate", c.name, v) for v in rotate_values(cd, c))
    return out


def rotate_values(cd: CompiledDevice, c: Any) -> list[float]:
    """Numbers (in the control's value unit) that separate every numeric rotate pattern that
    can match the control: each pattern value, and one value matching none of them."""
    unit = c.value_unit(cd.symbols.slots)
    vals: set[float] = set()
    for prim, tk, tv, vk, vv in cd.patterns.keys:
        if prim != "rotate" or vk != "num":
            continue
        if (tk == "name" and tv != c.name) or (tk == "kind" and tv != c.kind):
            continue
        try:
            vals.add(float(cd.units.convert(vv[0], vv[1], unit)))
        except ValueError:
            continue
    lo = c.range[0] if c.range is not None else 0.0
    other = lo if all(abs(lo - v) > 1e-6 * max(1.0, abs(v)) for v in vals) else max(vals) + 1
    return sorted(vals) + [float(other)]


@dataclass
class LetterSpace:
    """The consistency constraint over every atom of a device's rules."""

    cd: CompiledDevice
    space: StateSpace
    constraint: Any  # BDD: consistent letters
    actions: Any  # BDD: realizable action-atom assignments (state atoms free)
    state_atoms: list[tuple[str, C.LCond]]
    action_atoms: list[tuple[str, int]]

    @property
    def bdd(self) -> Any:
        return bdd_backend.guard_manager()

    def at_state(self, x: Sequence[Any]) -> Any:
        """Consistent letters whose state atoms are those of the state `x`."""
        b = self.bdd
        cube = {text: C.eval3(cond, list(x)) is True for text, cond in self.state_atoms}
        return b.cube(cube) & self.actions if cube else self.actions

    def pick(self, u: Any) -> frozenset[str] | None:
        """One letter (the set of true atoms) in the BDD `u`, or None if `u` is empty."""
        b = self.bdd
        if u == b.false:
            return None
        return frozenset(k for k, v in b.pick(u).items() if v)

    def is_consistent(self, u: Any) -> bool:
        return (u & self.constraint) != self.bdd.false

    def explain(self, letter: Iterable[str]) -> str:
        """`{press(OFF_BUTTON), load == ON}`: a letter as text, atoms in spec order."""
        order = {t: i for i, t in enumerate(a.text for a in self.cd.atoms)}
        items = sorted(letter, key=lambda t: order.get(t, len(order)))
        return "{" + ", ".join(items) + "}"


def build(cd: CompiledDevice, space: StateSpace) -> LetterSpace:
    b = bdd_backend.guard_manager()
    for a in cd.atoms:
        letters.rank(a.text)
    state = [(a.text, cd.conds[a.cond], a.deps) for a in cd.atoms if a.kind == "state"]
    acts = [(a.text, a.cond) for a in cd.atoms if a.kind == "action"]
    constraint = b.true
    for comp in _components(state):
        texts = [state[i][0] for i in comp]
        vals = all_valuations(space, [state[i][1] for i in comp])
        constraint &= _union(b, texts, vals)
    seen: set[tuple[bool, ...]] = {tuple(False for _ in acts)}
    for a in vocabulary(cd):
        bits = match_bits(cd.patterns, a, cd.symbols, cd.units)
        seen.add(tuple(bool((bits >> p) & 1) for _, p in acts))
    actions = _union(b, [t for t, _ in acts], sorted(seen))
    return LetterSpace(cd, space, constraint & actions, actions,
                       [(t, c) for t, c, _ in state], acts)


def _union(b: Any, texts: list[str], vals: Iterable[tuple[bool, ...]]) -> Any:
    for t in texts:
        bdd_backend.guard_var(t)
    out = b.false
    for v in vals:
        out |= b.cube(dict(zip(texts, v, strict=True))) if texts else b.true
    return out


def _components(state: list[tuple[str, C.LCond, frozenset[int]]]) -> list[list[int]]:
    """Atoms grouped by shared state variables (union-find over slots)."""
    parent = list(range(len(state)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    owner: dict[int, int] = {}
    for i, (_, _, deps) in enumerate(state):
        for s in deps:
            if s in owner:
                parent[find(i)] = find(owner[s])
            else:
                owner[s] = i
    groups: dict[int, list[int]] = {}
    for i in range(len(state)):
        groups.setdefault(find(i), []).append(i)
    return list(groups.values())
