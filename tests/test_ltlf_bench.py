"""The LTLf benchmark's own figures: sizes against MONA on the families and the shipped specs'
rule sets (times are printed by the script, never asserted)."""

from __future__ import annotations

from pathlib import Path

import pytest

from bench_support import load_benchmark
from macoplanner.compiler.ltlf import mona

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
    rows = load_benchmark("ltlf_bench").bench_families(quick=True, use_flloat=False, flloat_budget=1)
    assert rows
    for r in rows:
        assert r["ours_states"] <= r["mona_states"] <= r["ours_states"] + 1, r


def test_targets_say_missed_and_not_measured() -> None:
    targets = load_benchmark("ltlf_bench").targets

    def row(n: int, ours: int, mona_states: int, ratio: float) -> dict:
        return {"family": "invariants G(p->Xq)", "n": n, "ours_s": 0.001 * n,
                "ours_states": ours, "mona_states": mona_states, "ratio": ratio}

    good = [row(4, 17, 17, 0.2), row(8, 257, 257, 0.3)]
    assert [s for _, s, _ in targets(good)] == ["met", "met", "met"]
    assert [s for _, s, _ in targets([row(4, 17, 17, 0.2)])] == ["met", "not measured", "met"]
    bad = [row(4, 18, 17, 0.2), row(8, 257, 257, 3.5)]
    assert [s for _, s, _ in targets(bad)] == ["MISSED", "MISSED", "met"]
