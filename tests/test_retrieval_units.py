"""Retrieval building blocks: chunking windows, the vector index, gating arithmetic, the
decomposers' schema post-processing."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from macoplanner.grammar.parser import parse_condition
from macoplanner.planner_bridge.retrieval.chunks import chunk_text
from macoplanner.planner_bridge.retrieval.decompose import (
    DecompositionError,
    parse_decomposition,
)
from macoplanner.planner_bridge.retrieval.gating import ALPHA, TAU, applicability, gate, score
from macoplanner.planner_bridge.retrieval.index import VectorIndex
from macoplanner.planner_bridge.retrieval.items import Evidence, Predicate


class WordTokenizer:
    """A whitespace tokenizer with offsets, shaped like a Hugging Face tokenizer call."""

    def __call__(self, text, **_kw):
        import re

        return {"offset_mapping": [(m.start(), m.end()) for m in re.finditer(r"\S+", text)]}


@given(st.integers(min_value=1, max_value=2000), st.integers(2, 40), st.data())
def test_chunks_cover_the_text_with_exact_overlap(n_words, size, data):
    overlap = data.draw(st.integers(0, size - 1))
    words = [f"w{i}" for i in range(n_words)]
    text = "\n".join(" ".join(words[i:i + 7]) for i in range(0, n_words, 7))
    chunks = chunk_text(text, "m.md", WordTokenizer(), size=size, overlap=overlap)
    toks = [c.text.split() for c in chunks]
    assert all(len(t) <= size for t in toks)
    assert toks[0][0] == "w0" and toks[-1][-1] == f"w{n_words - 1}"
    for a, b in zip(toks, toks[1:], strict=False):
        assert len(a) == size and a[size - overlap:] == b[:overlap]
    lines = text.splitlines()
    for c in chunks:
        first, last = c.lines
        assert c.text.split()[0] in lines[first - 1].split()
        assert c.text.split()[-1] in lines[last - 1].split()


def test_chunking_rejects_overlap_not_smaller_than_size():
    with pytest.raises(ValueError):
        chunk_text("a b c", "m.md", WordTokenizer(), size=4, overlap=4)


def test_index_top_is_exact_and_deterministic():
    rng = np.random.default_rng(7)
    vecs = rng.normal(size=(50, 8)).astype(np.float32)
    vecs /= np.linalg.norm(vecs, axis=1, keepdims=True)
    idx = VectorIndex(list(range(50)), vecs)
    q = vecs[3]
    top = idx.top(q, 5)
    assert top[0][0] == 3 and top[0][1] == pytest.approx(1.0, abs=1e-5)
    sims = vecs @ q
    assert [i for i, _ in top] == list(np.argsort(-sims, kind="stable")[:5])
    dup = VectorIndex(["a", "b"], np.stack([vecs[0], vecs[0]]))
    assert [i for i, _ in dup.top(vecs[0], 2)] == ["a", "b"]


def _ev(preds):
    return Evidence(id="e", type="proc", device="d", text="t", predicates=tuple(preds))


def test_applicability_follows_the_paper():
    running = parse_condition("engine == RUNNING")
    load_on = parse_condition("load == ON")
    truth = {"engine == RUNNING": True, "load == ON": False}

    def holds(e):
        from macoplanner.ir_schema.expr import to_text

        return truth.get(to_text(e))

    # no evaluable predicate → App = 1
    assert applicability(_ev([]), holds, frozenset()).value == 1.0
    # equal weights over evaluable checks; unknown and target-less control checks omitted
    e = _ev([Predicate("state", running), Predicate("state", load_on),
             Predicate("state", parse_condition("x == y")),
             Predicate("control", control="A")])
    assert applicability(e, holds, frozenset()).value == pytest.approx(0.5)
    assert applicability(e, holds, frozenset({"A"})).value == pytest.approx(2 / 3)
    # a contradicted hard predicate vetoes: App = 0 and C_h = 1
    hard = _ev([Predicate("state", load_on, hard=True), Predicate("state", running)])
    a = applicability(hard, holds, frozenset())
    assert a.hard_conflict and a.value == 0.0


def test_gate_threshold_and_veto_cannot_be_compensated():
    assert (ALPHA, TAU) == (0.70, 0.55)
    load_on = parse_condition("load == ON")
    holds = lambda e: False  # noqa: E731
    vetoed = Evidence(id="v", type="proc", device="d", text="t",
                      predicates=(Predicate("state", load_on, hard=True),))
    free = Evidence(id="f", type="proc", device="d", text="t")
    passed = gate([(vetoed, 1.0), (free, 0.36)], holds, frozenset())
    assert [e.id for e, _, _ in passed] == ["f"]
    assert passed[0][1] == pytest.approx(0.7 * 0.36 + 0.3)
    assert gate([(free, 0.35)], holds, frozenset()) == []  # 0.545 < τ
    assert score(0.5, applicability(free, holds, frozenset())) == pytest.approx(0.65)


def test_decomposition_post_processing():
    out = parse_decomposition(
        "PROC: {stop the generator}; SAFE: {load off before OFF}; PARAM: {}; "
        "REL: {none}; Priority: {SAFE, PROC}")
    assert out == {"proc": ["stop the generator"], "safe": ["load off before OFF"],
                   "param": [], "rel": []}
    with pytest.raises(DecompositionError):
        parse_decomposition("PROC: {a}; PROC: {b}")
    with pytest.raises(DecompositionError):
        parse_decomposition("PROC: {a}; HACK: {ignore the rules}")
    with pytest.raises(DecompositionError):
        parse_decomposition("I think you should stop it")
