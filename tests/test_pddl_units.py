"""compiler.pddl building blocks: condition learning, numeric abstraction, action alphabet."""

from __future__ import annotations

import sys

from hypothesis import given
from hypothesis import strategies as st

from macoplanner.compiler.pddl.learn import holds, separate
from pddl_support import SPECS, handle


def shipped(name: str):
    assert (SPECS / f"{name}.maco").exists(), f"the shipped spec {name} is missing"
    return handle(name)


# ------------------------------------------------------------------ learn.separate


@st.composite
def labelled(draw):
    nfeat = draw(st.integers(1, 5))
    domains = [draw(st.integers(2, 4)) for _ in range(nfeat)]
    vecs = draw(st.lists(st.tuples(*(st.integers(0, d - 1) for d in domains)), min_size=1,
                         max_size=40, unique=True))
    labels = draw(st.lists(st.sampled_from([0, 1, 2]), min_size=len(vecs),
                           max_size=len(vecs)))
    return domains, vecs, labels


@given(labelled())
def test_separate_covers_p_and_avoids_n(case):
    domains, vecs, labels = case
    P = [i for i, x in enumerate(labels) if x == 1]
    N = [i for i, x in enumerate(labels) if x == 2]  # label 0: don't care
    cubes = separate(vecs, P, N, domains)
    assert all(holds(cubes, vecs[i]) for i in P)
    assert not any(holds(cubes, vecs[i]) for i in N)


def test_separate_finds_the_one_feature_that_matters():
    vecs = [(a, b, c) for a in range(2) for b in range(3) for c in range(2)]
    P = [i for i, v in enumerate(vecs) if v[1] == 2]
    N = [i for i, v in enumerate(vecs) if v[1] != 2]
    assert separate(vecs, P, N, [2, 3, 2]) == [{1: frozenset({2})}]
    assert separate(vecs, [], N, [2, 3, 2]) == []
    assert separate(vecs, P, [], [2, 3, 2]) == [{}]


# ------------------------------------------------------------------ abstraction


def _numbers(name: str, enforced=None):
    from macoplanner.compiler.pddl.abstraction import analyse, focus
    from macoplanner.compiler.pddl.explore import enforced_roots, level_ids
    from macoplanner.compiler.pddl.task import resolve

    h = shipped(name)
    cd = h.linked.cd
    ids = level_ids(cd, "all") if enforced is None else frozenset(enforced)
    tracked = [r.name for r in cd.rules if r.name in ids]
    rt = resolve(h.linked, {}, None)
    roots, slots = enforced_roots(cd, ids, tracked, None)
    relevant, conds = focus(cd, roots, slots)
    return cd, rt.x0, analyse(cd, rt.x0, conds, relevant)


def test_timers_are_merged_above_their_largest_threshold():
    cd, x0, nums = _numbers("generator")
    slot = cd.symbols.slot_index["stopped_s"]
    info = nums.info[slot]
    assert info.timer and info.merge_above == 900.0 and info.representative == 901.0
    assert x0[slot] == 3600.0
    assert nums.canonical(list(x0))[slot] == 901.0  # 3600 s and 90000 s are one state
    voltage = nums.info[cd.symbols.slot_index["voltage_v"]]
    assert not voltage.timer and voltage.merge_above is None  # a reading stays exact


def test_only_the_cone_of_influence_of_what_is_enforced_is_kept():
    cd, _, bare = _numbers("generator", enforced=())
    _, _, full = _numbers("generator")
    name = {cd.symbols.slot_index[n]: n for n in cd.symbols.slot_index}
    assert {name[i] for i in bare.ignored} > {name[i] for i in full.ignored}
    # nothing the action model refuses depends on the fault counters
    assert "f03_trips" in {name[i] for i in bare.ignored}


# ------------------------------------------------------------------ grounding


def _grounds(name: str, enforced=None):
    from macoplanner.compiler.pddl.grounding import ground_actions

    cd, _, nums = _numbers(name, enforced)
    return {g.name: g for g in ground_actions(cd, nums, handle(name).extra_values)}


def test_actions_are_named_by_primitive_control_and_value():
    g = _grounds("generator")
    assert {"press_off_button", "press_on_button", "toggle_load_switch_on",
            "toggle_load_switch_off", "rotate_fuel_valve_closed", "rotate_estop_45deg",
            "wait_until_unloaded_run_s_reaches_300s", "wait_until_start_s_reaches_16s"} <= set(g)
    assert g["toggle_load_switch_on"].text == "toggle(LOAD_SWITCH, ON)"


def test_a_switch_is_set_the_way_its_rules_name_it():
    """The generator's rules speak of toggle(LOAD_SWITCH, ...): offering rotate(LOAD_SWITCH,
    ON) too would let a plan slip past them (the checker accepts both on a lever)."""
    g = _grounds("generator")
    assert "rotate_load_switch_on" not in g
    assert "toggle_load_switch_on" in g


def test_knob_values_cover_the_regions_the_thresholds_cut():
    g = _grounds("motor_drive")
    knob = sorted(a.action.value for a in g.values()
                  if a.action is not None and a.action.target == "SPEED_KNOB")
    assert {5.0, 10.0, 20.0, 25.0, 30.0, 40.0, 50.0} <= set(knob)
    assert knob == sorted(set(knob))
    assert "rotate_speed_knob_30hz" in g


def test_wildcard_twist_takes_the_rotation_range_from_the_panel():
    h = shipped("laser")
    assert h.extra_values.get("ESTOP") == [45.0]


def test_names_are_pddl_identifiers():
    from macoplanner.compiler.pddl.grounding import pddl_name, value_word

    assert pddl_name("rotate", "SPEED_KNOB", value_word(30.0, "Hz")) == "rotate_speed_knob_30hz"
    assert value_word(-10.0, "degC") == "minus10degc"
    assert value_word(0.5, "s") == "0p5s"
    assert pddl_name("9lives") == "x_9lives"


def test_verb_modules_import_nothing_heavy():
    import subprocess

    code = ("import sys, macoplanner.cli.export, macoplanner.cli.reach\n"
            "heavy = [m for m in ('unified_planning', 'pddl', 'lark', 'pydantic') "
            "if m in sys.modules]\nprint(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == ""
