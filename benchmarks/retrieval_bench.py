"""Retrieval benchmark: the paper's four retrieval configurations on an annotated set.

    python benchmarks/retrieval_bench.py [--set benchmarks/retrieval_set.jsonl]
        [--model NAME_OR_PATH] [--cache-dir DIR] [--json]

The set (`retrieval_set.jsonl`, 104 queries over the four shipped manuals) was annotated by
hand from the specs and manuals: each query has an instruction, a device state, and the gold
evidence a planner needs for it *in that state* (procedures whose precondition holds, the rules
and FSMs governing the task's actions, safety clauses whose trigger holds now or during the
task, the parameters and control relations involved), as evidence item ids with their manual
line spans; `distractors` are related items the state makes inapplicable (not gold). The
annotation was checked against the checker (gold procedures applicable, distractor
procedures and clauses not), never against retriever output.

Configurations (`retrieval.pipeline`): dense (one query, one flat index), decomp (+ query
decomposition), typed (+ typed indices), gated (+ evidence gating: the full system). Metrics
per K ∈ {8, 12, 16}: Hit, Recall, Precision (over the items returned, which gating may make
fewer than K), F1 and nDCG with binary relevance, macro-averaged over queries; plus query
latency and index build time. With the default fresh cache directory every embedding is
computed, so the build time is a cold build.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ("dense", "decomp", "typed", "gated")
KS = (8, 12, 16)
LABELS = {"dense": "Dense only", "decomp": "+ decomposition", "typed": "+ typed indices",
          "gated": "+ gating (full)"}


def canonical(item_id: str) -> str:
    """Relation ids carry their position in the spec (`rel12:A:left_of:B`); compare them by
    what they say, so re-ordering relations in a spec does not change the gold."""
    if item_id.startswith("rel") and ":" in item_id:
        head, rest = item_id.split(":", 1)
        if head[3:].isdigit():
            return "rel:" + rest
    return item_id


def metrics(ranked: list[str], gold: set[str], k: int) -> dict[str, float]:
    top = ranked[:k]
    rel = [1 if canonical(i) in gold else 0 for i in top]
    hits = sum(rel)
    recall = hits / len(gold)
    precision = hits / len(top) if top else 0.0
    f1 = 2 * precision * recall / (precision + recall) if hits else 0.0
    dcg = sum(r / math.log2(n + 2) for n, r in enumerate(rel))
    idcg = sum(1 / math.log2(n + 2) for n in range(min(len(gold), k)))
    return {"hit": float(hits > 0), "recall": recall, "precision": precision, "f1": f1,
            "ndcg": dcg / idcg}


def load_set(path: Path) -> list[dict[str, Any]]:
    with path.open(encoding="utf-8") as fh:
        return [json.loads(line) for line in fh if line.strip()]


def check_spans(queries: list[dict[str, Any]], items: dict[str, dict[str, Any]]) -> list[str]:
    """Gold ids that no longer exist, or whose manual file changed, in the current specs."""
    out = []
    for q in queries:
        have = items[q["device"]]
        for g in q["gold"]:
            e = have.get(canonical(g["id"]))
            if e is None:
                out.append(f"{q['id']}: gold item {g['id']} is not in the specs")
            elif e.file != g["file"]:
                out.append(f"{q['id']}: {g['id']} cites {e.file}, the set says {g['file']}")
    return out


def run(args: argparse.Namespace) -> dict[str, Any]:
    if args.cache_dir:
        return _run(args, Path(args.cache_dir))
    with tempfile.TemporaryDirectory(prefix="mp-emb-") as tmp:
        return _run(args, Path(tmp))


def _run(args: argparse.Namespace, cache: Path) -> dict[str, Any]:
    sys.path.insert(0, str(ROOT / "src"))
    import os

    os.chdir(ROOT)  # manual paths in the specs are relative to the repository
    from macoplanner.planner_bridge import evidence as ev
    from macoplanner.planner_bridge.retrieval.encoder import DEFAULT_MODEL
    from macoplanner.planner_bridge.retrieval.items import evidence_items
    from macoplanner.planner_bridge.retrieval.pipeline import Retriever
    from macoplanner.planner_bridge.session import open_session

    queries = load_set(Path(args.set))
    t0 = time.perf_counter()
    enc = ev.encoder(args.model or DEFAULT_MODEL, cache)
    model_load = time.perf_counter() - t0
    devices = sorted({q["device"] for q in queries})
    sessions = {d: open_session(["specs"], d, {}) for d in devices}
    build: dict[str, float] = {}
    retrievers: dict[str, Any] = {}
    items: dict[str, dict[str, Any]] = {}
    for d in devices:
        t0 = time.perf_counter()
        retrievers[d] = Retriever(sessions[d].ir, enc)
        build[d] = time.perf_counter() - t0
        items[d] = {canonical(e.id): e for e in evidence_items(sessions[d].ir)}
    problems = check_spans(queries, items)
    if problems:
        raise SystemExit("the retrieval set does not match the specs:\n" + "\n".join(problems))
    results: dict[str, dict[int, list[dict[str, float]]]] = {c: {k: [] for k in KS}
                                                             for c in CONFIGS}
    latency: dict[str, list[float]] = {c: [] for c in CONFIGS}
    returned: dict[str, list[int]] = {c: [] for c in CONFIGS}
    encode_s: list[float] = []
    for q in queries:
        s = open_session(["specs"], q["device"], q["state"])
        r = retrievers[q["device"]]
        holds = s.holds()
        m_t = s.given_state()
        gold = {canonical(g["id"]) for g in q["gold"]}
        t0 = time.perf_counter()  # the query embeddings, computed (cold) for every config
        for c in CONFIGS:
            r.retrieve(q["instruction"], m_t, holds, k=KS[0], config=c)
        encode_s.append(time.perf_counter() - t0)
        for c in CONFIGS:
            for k in KS:
                t0 = time.perf_counter()  # warm: embeddings from the cache, ranking and gating
                got = r.retrieve(q["instruction"], m_t, holds, k=k, config=c)
                dt = time.perf_counter() - t0
                if k == KS[0]:
                    latency[c].append(dt)
                    returned[c].append(len(got))
                results[c][k].append(metrics([x.evidence.id for x in got], gold, k))
    table = {}
    for c in CONFIGS:
        table[c] = {k: {m: statistics.fmean(x[m] for x in results[c][k])
                        for m in ("hit", "recall", "precision", "f1", "ndcg")} for k in KS}
    lat = {c: {"mean_ms": 1000 * statistics.fmean(v),
               "p50_ms": 1000 * statistics.median(v),
               "p95_ms": 1000 * sorted(v)[max(0, math.ceil(0.95 * len(v)) - 1)]}
           for c, v in latency.items()}
    return {"queries": len(queries), "devices": devices, "model": enc.name,
            "cold_query_s": {"mean": statistics.fmean(encode_s),
                             "p95": sorted(encode_s)[max(0, math.ceil(0.95 * len(encode_s)) - 1)]},
            "model_load_s": model_load, "index_build_s": build,
            "index_items": {d: len(retrievers[d].items) for d in devices},
            "metrics": table, "latency": lat,
            "mean_returned_at_8": {c: statistics.fmean(v) for c, v in returned.items()},
            "single_multi": [sum(q["kind"] == "single" for q in queries),
                             sum(q["kind"] == "multi" for q in queries)]}


def render(res: dict[str, Any]) -> str:
    out = [f"retrieval benchmark: {res['queries']} queries "
           f"({res['single_multi'][0]} single-, {res['single_multi'][1]} multi-evidence) over "
           f"{', '.join(res['devices'])}; encoder {res['model']}", ""]
    head = f"{'configuration':<18}" + "".join(
        f" | {m}@{k:<2}" for k in KS for m in ("Hit", "R", "P", "F1", "nDCG"))
    out.append(head)
    out.append("-" * len(head))
    for c in CONFIGS:
        row = f"{LABELS[c]:<18}"
        for k in KS:
            t = res["metrics"][c][k]
            row += "".join(f" | {t[m]:>{len(name) + 3}.3f}" for m, name in
                           (("hit", "Hit"), ("recall", "R"), ("precision", "P"), ("f1", "F1"),
                            ("ndcg", "nDCG")))
        out.append(row)
    out.append("")
    cold = res["cold_query_s"]
    out.append(f"query latency, first call (all four configurations; query embeddings computed "
               f"unless --cache-dir holds them): mean {1000 * cold['mean']:.0f} ms, p95 "
               f"{1000 * cold['p95']:.0f} ms")
    out.append("query latency at K=8, warm (query embeddings cached: ranking, gating):")
    for c in CONFIGS:
        lat = res["latency"][c]
        out.append(f"  {LABELS[c]:<18} mean {lat['mean_ms']:7.1f} ms   p50 {lat['p50_ms']:7.1f} ms"
                   f"   p95 {lat['p95_ms']:7.1f} ms   items returned {res['mean_returned_at_8'][c]:.2f}")
    out.append("")
    out.append(f"model load {res['model_load_s']:.1f} s; index build (IR items → embeddings → "
               "indices; cold unless --cache-dir holds them):")
    for d in res["devices"]:
        out.append(f"  {d:<12} {res['index_items'][d]:>4} items  {res['index_build_s'][d]:6.2f} s")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--set", default=str(ROOT / "benchmarks" / "retrieval_set.jsonl"))
    p.add_argument("--model", default=None, help="sentence-transformers model name or path")
    p.add_argument("--cache-dir", default=None,
                   help="embedding cache (default: a fresh temporary folder, i.e. cold)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    args = p.parse_args(argv)
    res = run(args)
    sys.stdout.write(json.dumps(res, indent=2) + "\n" if args.json else render(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
