"""benchmarks/stuck_probe.py on a barely trained lever policy: the failed trials are replayed
exactly (the record's modes), each gets its candidates ranked and forced; bad input exits 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LEVER = ROOT / "tasks" / "lever.yaml"


def test_failures_are_replayed_ranked_and_forced(bench_script, tmp_path: Path, capsys) -> None:
    tables, probe = bench_script("tables"), bench_script("stuck_probe")
    argv = ["lever", "--k", "1", "--trials", "2", "--episodes", "2", "--epochs", "1",
            "--max-steps", "3", "--no-planner", "--workers", "1", "--quiet", "--seed", "5",
            "--out", str(tmp_path / "out"), "--runs", str(tmp_path / "runs")]
    assert tables.main(argv) == 0
    # the default roll-out (standstills, detours) names the report
    report = tmp_path / "out" / "lever" / "policy-seed0-standstill-detours1-3.json"
    trials = json.loads(report.read_text())["trials"]
    failed = [i for i, t in enumerate(trials) if not t["success"]]
    assert failed, "the 2-episode policy is expected to miss the goal from these starts"
    capsys.readouterr()
    out = tmp_path / "probe.json"
    assert probe.main([str(LEVER), str(report), "--last", "5", "--decisions", "3",
                       "--detours", "1", "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    assert json.loads(capsys.readouterr().out) == res
    s = res["summary"]
    assert s["probed"] == len(failed) and s["diverged"] == 0
    from reactdsl.compiler import compile_task
    from reactdsl.plan import goal_distances

    compiled = compile_task(LEVER, tmp_path / "build")
    graph, dist = compiled.graph, goal_distances(compiled)
    assert sorted(dist.values()) == [0, 1, 2]  # closed - grasped - open, a chain
    for row in res["trials"]:
        rec = trials[row["trial"]]
        assert row["trial"] in failed and row["mode"] in rec["modes"]
        assert row["t_s"] == pytest.approx(len(rec["actions"]) - 5)  # 1 Hz, 5 from the end
        assert row["rollout_choice"] in map(int, row["rollout_scores"])
        # the one neighbour a transition closer to the goal
        assert [c["action"] for c in row["candidates"]] == [
            n for n in graph.neighbours(row["mode_index"]) if dist[n] < dist[row["mode_index"]]]
        for c in row["candidates"]:
            assert c["rank"] is None or c["rank"] >= 1
            assert (c["switched_in"] is None) == (c["to"] is None)
            assert c["switched_in"] is None or 1 <= c["switched_in"] <= 3
            # a candidate that does not switch is retried after each random target
            assert ("detours" in c) == (c["switched_in"] is None)
            for d in c.get("detours", []):
                assert d["for"] == 1 and 1 <= d["switched_in"] <= 3 and d["target"] >= 0
    assert s["stalled_candidates_tried_with_detours"] == sum(
        "detours" in c for r in res["trials"] for c in r["candidates"])


def test_a_file_that_is_not_a_report_exits_2(bench_script, tmp_path: Path, capsys) -> None:
    probe = bench_script("stuck_probe")
    bad = tmp_path / "bad.json"
    bad.write_text('{"summary": {}}')
    assert probe.main([str(LEVER), str(bad)]) == 2
    assert "not an evaluation report" in capsys.readouterr().err
    assert probe.main([str(LEVER), str(bad), "--detours", "0"]) == 2
    assert "--detours" in capsys.readouterr().err
