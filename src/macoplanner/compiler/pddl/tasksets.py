"""Task sets for the PDDL diagnostics: procedure tasks and the generated reachable subset.

* `procedure_tasks`: for every procedure of a device with a postcondition, "from a state where
  its precondition holds, reach its postcondition". The state is the `given` of a spec test
  that runs the procedure and expects it to be accepted (the spec authors' own example), else
  the spec's defaults with what the precondition pins down (`checker.abstraction.forced`).
* `diagnostic_subset`: the paper's PDDL diagnostic subset — reachable tasks generated
  deterministically from seeded random walks over the action model with every rule enforced
  (each step is a legal step of the verifier's own rollout), the goal being a few variables of
  the walk's end state that differ from the start.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from macoplanner.compiler.semantics.values import fmt_number

if TYPE_CHECKING:
    from macoplanner.ir_schema import model as M


@dataclass(frozen=True)
class TaskSpec:
    """A task.json document plus where it comes from."""

    name: str
    device: str
    initial_state: dict[str, Any]
    goal: dict[str, Any] | str
    length: int | None = None  # a known plan length (the procedure's, the walk's)

    def document(self) -> dict[str, Any]:
        return {"device": self.device, "initial_state": dict(self.initial_state),
                "goal": self.goal}


def _scalar(v: Any) -> Any:
    from macoplanner.ir_schema import expr as X

    if isinstance(v, X.Ref):
        return v.name
    if isinstance(v, X.BoolLit):
        return v.value
    if isinstance(v, X.Quantity):
        return f"{fmt_number(v.value)} {v.unit}" if v.unit else v.value
    return v


def procedure_tasks(device: M.Device, linked: Any) -> list[TaskSpec]:
    """One task per procedure with a `post` (IR `device`, its linked compiled model)."""
    from macoplanner.compiler.semantics import conditions as C
    from macoplanner.compiler.semantics.abstraction import abstract, forced
    from macoplanner.compiler.semantics.procedures import instantiate
    from macoplanner.ir_schema import expr as X

    cd = linked.cd
    low = C.Lowerer(cd.symbols, cd.units)
    out = []
    for proc in device.procedures:
        if proc.post is None:
            continue
        given = next((t.given for t in device.tests if t.run == proc.name
                      and t.expect == "accepted"), None)
        if given is not None:
            init = {k: _scalar(v) for k, v in given.items()}
        else:
            init = {}
            if proc.pre is not None:
                for slot, v in forced(low.lower(proc.pre)):
                    init[cd.symbols.slots[slot].name] = v
        x0 = abstract(cd, init).values
        if proc.pre is not None and C.eval3(low.lower(proc.pre), x0) is not True:
            continue  # no state at hand where the precondition holds
        length = len(instantiate(linked, device, proc.name, x0).actions)
        out.append(TaskSpec(proc.name, device.name, init, X.to_text(proc.post), length))
    return out


def diagnostic_subset(handles: list[Any], n: int = 50, *, seed: int = 20240611,
                      starts: dict[str, list[dict[str, Any]]] | None = None,
                      max_states: int = 1500) -> list[TaskSpec]:
    """`n` reachable tasks spread over the devices (round robin), reproducible from `seed`.
    Walks start from the spec's defaults and from the given `starts` (partial states)."""
    from macoplanner.compiler.pddl.explore import explore_task, level_ids
    from macoplanner.compiler.pddl.task import resolve

    rng = random.Random(seed)
    pools = []
    for h in handles:
        for init in [{}, *(starts or {}).get(h.name, [])]:
            rt = resolve(h.linked, init, None)
            ex = explore_task(h.linked, rt.x0, None, level_ids(h.linked.cd, "all"),
                              max_nodes=max_states, truncate=True, extra_values=h.extra_values)
            pools.append((h, ex, init))
    out: list[TaskSpec] = []
    seen: set[tuple[str, str]] = set()
    tries = 0
    while len(out) < n and tries < 50 * n:
        h, ex, init = pools[rng.randrange(len(pools))] if tries % 2 else pools[
            (tries // 2) % len(pools)]
        tries += 1
        task = _walk_task(h, ex, init, rng, len(out))
        if task is None:
            continue
        key = (task.device, repr(sorted(task.initial_state.items())),
               repr(sorted(task.goal.items())) if isinstance(task.goal, dict) else task.goal)
        if key in seen:
            continue
        seen.add(key)
        out.append(task)
    return out


def _walk_task(h: Any, ex: Any, init: dict[str, Any], rng: random.Random, k: int
               ) -> TaskSpec | None:
    """A random walk of 3 to 12 legal steps from the initial state, ending in the last state
    on it where a plan may end (every rule's automaton accepts); the goal: one to three enum,
    boolean or setpoint variables of that state that differ from the start. `length`: the
    shortest plan to the goal in the explored part."""
    sym = h.linked.cd.symbols
    node = last = 0
    for _ in range(rng.randint(3, 12)):
        n = ex.nodes[node]
        moves = [e for e in n.edges if e.succ is not None and e.succ != node]
        if not moves:
            break
        node = rng.choice(moves).succ
        if ex.finishable(ex.nodes[node]):
            last = node
    node = last
    start, end = ex.nodes[0].values, ex.nodes[node].values
    changed = []
    for i, s in enumerate(sym.slots):
        if start[i] == end[i] or i in ex.numbers.ignored:
            continue
        info = ex.numbers.info.get(i)
        if s.type == "number" and (info is None or info.timer):
            continue  # timers: their exact values are artefacts of the walk
        changed.append(i)
    if not changed:
        return None
    pick = sorted(rng.sample(changed, min(len(changed), rng.randint(1, 3))))
    # the shortest way to the goal in the explored part: mostly keep tasks that need a plan of
    # two steps or more (a one-step goal says little about the encoding)
    depth = min(n.depth for n in ex.nodes
                if ex.finishable(n) and all(n.values[i] == end[i] for i in pick))
    if depth <= 1 and rng.random() < 0.8:
        return None
    goal = {}
    for i in pick:
        v = end[i]
        goal[sym.slots[i].name] = (float(v) if isinstance(v, float) else v)
    return TaskSpec(f"{h.name}_walk_{k:02d}", h.name, dict(init), goal, depth)


SHIPPED_DEVICES = ("generator", "engine", "motor_drive", "laser")


def shipped_subset(specs: str, n: int = 50, *, seed: int = 20240611) -> list[TaskSpec]:
    """The diagnostic subset of the shipped devices found in `specs`: walks from the
    defaults and from the initial states of up to three procedure tasks per device."""
    from macoplanner.compiler.pddl.loading import load_device
    from macoplanner.grammar.loader import load_spec

    res = load_spec([specs])
    names = [d for d in SHIPPED_DEVICES if res.spec.device(d) is not None]
    handles = [load_device(specs, d) for d in names]
    starts = {}
    for h in handles:
        tasks = procedure_tasks(res.spec.device(h.name), h.linked)
        starts[h.name] = [t.initial_state for t in tasks if t.initial_state][:3]
    return diagnostic_subset(handles, n, seed=seed, starts=starts)
