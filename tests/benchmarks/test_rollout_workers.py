"""``benchmarks/rollout_workers.py``: the same decisions with 1 and 2 roll-out workers, and
the figures of each."""

from __future__ import annotations

import json


def test_the_benchmark_compares_the_same_decisions(bench_script, capsys) -> None:
    bench = bench_script("rollout_workers")
    assert bench.main(["--episodes", "1", "--decisions", "2", "--workers", "1,2"]) == 0
    out = json.loads(capsys.readouterr().out)
    one, two = out["by_workers"]["1"], out["by_workers"]["2"]
    assert one["decisions"] == two["decisions"] == 2
    assert one["paired_ratio_median"] == 1.0 and two["paired_ratio_median"] > 0.0
    assert 0.0 < two["median_s"] <= two["max_s"]
