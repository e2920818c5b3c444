"""The LTLf benchmark's own figures: sizes against MONA on the families and the shipped specs'
rule sets (times are printed by the script, never asserted)."""

from __future__ import annotations

from pathlib import Path

import pytest

from bench_support import load_benchmark
from macoplanner.compiler.ltlf import mona
from macoplanner.grammar.ltlf import parse_formula

ROOT = Path(__file__).resolve().parent.parent
pytest.importorskip("ltlf2dfa", reason="ltlf2dfa (extra `ltl-ref`) is not installed")
pytestmark = pytest.mark.skipif(not mona.available(), reason="the `mona` binary is not installed")


def test_every_shipped_device_is_benchmarked_and_never_larger_than_mona() -> None:
    rows = load_benchmark("ltlf_bench").bench_devices(ROOT / "specs")
    futures = {r["family"] for r in rows if r["family"].endswith(" future")}
    assert futures == {f"spec {d} future" for d in ("engine", "generator", "laser", "motor_drive")}
    for r in rows:
        assert r["n"] >= 1 and r["ours_states"] >= 1 and r["separate_s"] >= 0
        if r["family"].endswith(" future"):
            assert "mona_error" not in r, r
            assert r["ours_states"] <= r["mona_states"], r
        else:
            assert r["mona_error"] == "past operators"


def test_the_families_match_mona_state_for_state() -> None:
    bench = load_benchmark("ltlf_bench")
    rows = bench.bench_families(quick=True, use_flloat=False, flloat_budget=1)
    assert rows
    for r in rows:
        if r["n"] > bench.MONA_MAX_N.get(r["family"], r["n"]):
            assert r["mona_error"].startswith("not run"), r
            continue
        assert r["ours_states"] <= r["mona_states"] <= r["ours_states"] + 1, r
    chains = {r["n"]: r for r in rows if r["family"] == bench.UNTIL}
    assert set(chains) == {4, 8, 64}
    for n, r in chains.items():
        assert r["ours_states"] == n + 2, r
        if n <= 8:
            assert r["mona_states"] == n + 2, r  # MONA's trace automaton is minimal here


def test_until_chain_sizes_match_mona_for_small_n() -> None:
    bench = load_benchmark("ltlf_bench")
    for n in range(1, 7):
        r = bench.bench_formula(bench.UNTIL, n, parse_formula(bench.until(n)),
                                use_flloat=False, flloat_budget=1)
        assert r["ours_states"] == r["mona_states"] == n + 2, r


def test_targets_say_missed_and_not_measured() -> None:
    targets = load_benchmark("ltlf_bench").targets

    def row(n: int, ours: int, mona_states: int, ratio: float) -> dict:
        return {"family": "invariants G(p->Xq)", "n": n, "ours_s": 0.001 * n,
                "ours_states": ours, "mona_states": mona_states, "ratio": ratio}

    rest = ["not measured"] * 4  # until chains, start-up
    good = [row(4, 17, 17, 0.2), row(8, 257, 257, 0.3)]
    assert [s for _, s, _ in targets(good)] == ["met", "met", "met", *rest]
    assert [s for _, s, _ in targets([row(4, 17, 17, 0.2)])] == [
        "met", "not measured", "met", *rest]
    bad = [row(4, 18, 17, 0.2), row(8, 257, 257, 3.5)]
    assert [s for _, s, _ in targets(bad)] == ["MISSED", "MISSED", "met", *rest]


def test_until_and_startup_targets() -> None:
    bench = load_benchmark("ltlf_bench")

    def chain(n: int, ours: int, mona_states: int | None, ours_s: float = 0.01) -> dict:
        r = {"family": bench.UNTIL, "n": n, "ours_s": ours_s, "ours_states": ours}
        if mona_states is not None:
            r.update(mona_states=mona_states, mona_s=1.0, ratio=ours_s)
        return r

    def states(rows: list[dict], startup: dict | None = None) -> list[str]:
        return [s for _, s, _ in bench.targets(rows, startup)][3:]

    good = [chain(4, 6, 6), chain(16, 18, 18), chain(64, 66, None, 0.05)]
    fast = {"first_s": 0.002, "mona_s": 0.004, "first_ratio": 0.5}
    assert states(good, fast) == ["met", "met", "met", "met"]
    assert states(good[:2]) == ["not measured", "met", "not measured", "not measured"]
    bad = [chain(4, 6, 7), chain(16, 18, 18, 2.0), chain(64, 67, None, 0.5)]
    slow = {**fast, "first_s": 0.008, "first_ratio": 2.0}
    assert states(bad, slow) == ["MISSED", "MISSED", "MISSED", "MISSED"]


def test_startup_is_measured_in_a_fresh_process() -> None:
    row = load_benchmark("ltlf_bench").bench_startup(repeat=1)
    assert 0 < row["first_s"] < row["process_s"] and 0 < row["import_s"] < row["process_s"]
    assert row["mona_s"] > 0 and row["first_ratio"] == row["first_s"] / row["mona_s"]
