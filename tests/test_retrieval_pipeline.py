"""Retrieval end to end: the encoder's disk cache, App() through the checker, gating over a
small hand-annotated set (every 4th query of `benchmarks/retrieval_set.jsonl`)."""

from __future__ import annotations

import copy
import json
import statistics
from pathlib import Path

import numpy as np
import pytest

from macoplanner.grammar.parser import parse_condition
from macoplanner.planner_bridge import evidence as ev
from macoplanner.planner_bridge.retrieval.encoder import DEFAULT_MODEL
from macoplanner.planner_bridge.retrieval.pipeline import Retriever
from macoplanner.planner_bridge.session import open_session

SET = Path("benchmarks/retrieval_set.jsonl")


@pytest.fixture(scope="module")
def enc():
    return ev.encoder(DEFAULT_MODEL)


@pytest.fixture(scope="module")
def subset():
    rows = [json.loads(line) for line in SET.read_text(encoding="utf-8").splitlines()]
    return rows[::4]


def canonical(i):
    head, _, rest = i.partition(":")
    return "rel:" + rest if head.startswith("rel") and head[3:].isdigit() else i


def test_holds_is_the_checkers_evaluation_over_abs():
    s = open_session(["specs"], "motor_drive", {"power": "ON", "direction": "FWD"})
    holds = s.holds()
    assert holds(parse_condition("power == ON & direction != OFF")) is True
    assert holds(parse_condition("LED_READY == ON")) is True  # LED logic, lowered by the checker
    assert holds(parse_condition("STOPPED")) is True  # a mode
    assert holds(parse_condition("speed_hz >= 20 Hz")) is True  # units
    assert holds(parse_condition("no_such_thing == ON")) is None  # cannot be evaluated: omitted
    stale = open_session(["specs"], "motor_drive", {
        "format": "device-memory",
        "control_states": {"power": "ON"}, "timestamp": 0.0, "now": 60.0})
    assert stale.holds()(parse_condition("power == ON")) is None  # unknown after Abs()


def test_gating_vetoes_procedures_whose_precondition_the_state_contradicts(enc, subset):
    vetoed = 0
    for q in subset:
        s = open_session(["specs"], q["device"], q["state"])
        holds = s.holds()
        r = ev.retriever(s, enc)
        pre = {p.name: p.pre for p in s.ir.procedures}
        got = r.retrieve(q["instruction"], s.given_state(), holds, k=8, config="gated")
        for x in got:
            if x.evidence.type == "proc" and pre[x.evidence.id] is not None:
                assert holds(pre[x.evidence.id]) is not False, (q["id"], x.evidence.id)
        typed = r.retrieve(q["instruction"], s.given_state(), holds, k=8, config="typed")
        vetoed += sum(1 for x in typed if x.evidence.type == "proc"
                      and pre[x.evidence.id] is not None
                      and holds(pre[x.evidence.id]) is False)
    assert vetoed > 0  # without gating such procedures do come up


def ndcg(ranked, gold, k=8):
    import math

    rel = [canonical(i) in gold for i in ranked[:k]]
    dcg = sum(1 / math.log2(n + 2) for n, r in enumerate(rel) if r)
    return dcg / sum(1 / math.log2(n + 2) for n in range(min(len(gold), k)))


def test_gated_typed_retrieval_ranks_the_annotated_evidence_better_than_dense(enc, subset):
    scores = {"dense": [], "gated": []}
    hits = 0
    for q in subset:
        s = open_session(["specs"], q["device"], q["state"])
        r = ev.retriever(s, enc)
        gold = {canonical(g["id"]) for g in q["gold"]}
        for c in scores:
            got = [x.evidence.id for x in r.retrieve(q["instruction"], s.given_state(),
                                                      s.holds(), k=8, config=c)]
            scores[c].append(ndcg(got, gold))
            if c == "gated":
                hits += bool(gold & {canonical(i) for i in got})
    assert statistics.fmean(scores["gated"]) >= statistics.fmean(scores["dense"])
    assert hits >= 0.85 * len(subset)


def test_the_annotated_set_matches_the_specs(subset):
    from macoplanner.planner_bridge.retrieval.items import evidence_items

    rows = [json.loads(line) for line in SET.read_text(encoding="utf-8").splitlines()]
    assert len(rows) >= 100 and len({r["id"] for r in rows}) == len(rows)
    items = {}
    for r in rows:
        if r["device"] not in items:
            s = open_session(["specs"], r["device"], {})
            items[r["device"]] = {canonical(e.id): e for e in evidence_items(s.ir)}
        for g in r["gold"]:
            e = items[r["device"]][canonical(g["id"])]
            assert e.file == g["file"] and g["lines"][0] <= e.lines[0] <= g["lines"][1]
            text = Path(g["file"]).read_text(encoding="utf-8").splitlines()
            assert text[g["lines"][0] - 1].strip()  # the span points at manual text


def test_embeddings_are_cached_on_disk_by_model_and_content(enc, tmp_path):
    mine = copy.copy(enc)
    mine.cache_dir = tmp_path
    v = mine.encode(["Press START only when READY is lit."], kind="passage")
    files = list(tmp_path.rglob("*.npy"))
    assert len(files) == 1 and np.allclose(np.load(files[0]), v[0])

    class NoModel:
        def encode(self, *a, **kw):
            raise AssertionError("the cache should have answered")

    cached = copy.copy(mine)
    cached._model = NoModel()
    assert np.allclose(cached.encode(["Press START only when READY is lit."]), v)
    other = copy.copy(mine)
    other.name = "another-model"  # same text, another model: another key
    assert other._key("x") != mine._key("x")
    e5 = copy.copy(mine)
    e5.is_e5 = True
    assert e5._prefix("query") == "query: " and mine._prefix("query") == ""
    assert np.allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-5)  # L2-normalized


def test_raw_chunks_carry_their_manual_lines(enc):
    s = open_session(["specs"], "generator", {})
    r = Retriever(s.ir, enc)
    got = r.retrieve("switch off the load before pressing OFF", {}, s.holds(), k=4,
                     config="raw")
    assert got and all(x.evidence.type == "chunk" for x in got)
    lines = Path(got[0].evidence.file).read_text(encoding="utf-8").splitlines()
    a, b = got[0].evidence.lines
    first = got[0].evidence.text.strip().splitlines()[0].strip()
    assert first[:20] in "\n".join(lines[a - 1:b])
