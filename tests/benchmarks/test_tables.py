"""A reduced run of the protocol command (benchmarks/tables.py): lever, K = 1, one trial, a
tiny training budget; a second run redoes nothing."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from reactdsl.control.revision import CONTROLLER_REVISION

ROOT = Path(__file__).resolve().parents[2]


def test_reduced_protocol_on_lever_and_resume(bench_script, tmp_path: Path, capsys) -> None:
    tables = bench_script("tables")
    argv = ["lever", "--k", "1", "--trials", "1", "--episodes", "2", "--epochs", "1",
            "--max-steps", "3", "--no-rollout", "--planner-nodes", "60",
            "--planner-budget-s", "300", "--workers", "1", "--quiet", "--seed", "3",
            "--out", str(tmp_path / "out"), "--runs", str(tmp_path / "runs")]
    assert tables.main(argv) == 0
    first = capsys.readouterr()
    assert "Table I" in first.out and "Table II" in first.out
    # the paper's observation, t in it, by default (env/observation.py)
    head = "| lever (K = 1, quick, 2 episodes, 1 epochs) |"
    assert head in first.out
    res = json.loads((tmp_path / "out" / "tables.json").read_text())["lever"]
    assert res["k"] == 1 and len(res["policies"]) == 1
    report = tmp_path / "out" / "lever" / "policy-seed0.json"
    pol = json.loads(report.read_text())
    assert pol["summary"]["train"]["observe_time"] is True
    assert pol["summary"]["trials"] == 1 and pol["summary"]["train"]["episodes"] == 2
    plan = json.loads((tmp_path / "out" / "lever" / "planner.json").read_text())
    assert plan["summary"]["trials"] == 1 and len(plan["trials"]) == 1
    # the planner solves this start (seed 3) in ~9 nodes; it finds plans for ~40 % of lever
    # starts within 30 CPU s (docs/results.md)
    assert plan["summary"]["planning_success_rate"] == 1.0
    t0 = time.perf_counter()
    assert tables.main(argv) == 0                              # resumes: nothing redone
    second = capsys.readouterr()
    assert time.perf_counter() - t0 < 20
    assert "evaluation kept" in second.err and "1 trials kept" in second.err
    assert json.loads(report.read_text()) == pol
    # a kept planner run is left as it was (its wall time is the run's, not this check's)
    assert json.loads((tmp_path / "out" / "lever" / "planner.json").read_text()) == plan
    # --kept-only builds the same tables from the files alone; a seed with no file is left out
    assert tables.main([*argv, "--kept-only", "--k", "2"]) == 0
    third = capsys.readouterr()
    assert "policy seed 1: no evaluation" in third.err and "planner: kept" in third.err
    assert head in third.out
    assert json.loads((tmp_path / "out" / "tables.json").read_text())["lever"]["success"] == \
        res["success"]
    empty = tmp_path / "empty"
    assert tables.main([*argv, "--kept-only", "--out", str(empty)]) == 0
    fourth = capsys.readouterr()
    assert "| lever (K = 0, quick) |" in fourth.out
    # a kept evaluation or policy of another recipe is refused, not put in the table
    for where in ("--out", "--runs"):
        other = [*argv, "--episodes", "3"]
        if where == "--runs":
            other += ["--out", str(tmp_path / "out2")]
        with pytest.raises(SystemExit) as exc:
            tables.main(other)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert "another recipe (episodes 2, asked 3)" in err, err
    # a report or planner run by older controllers whose change reaches the task: made again
    planner = tmp_path / "out" / "lever" / "planner.json"
    for path in (report, planner):
        data = json.loads(path.read_text())
        data.pop("controller_revision", None)
        data["summary"]["controller_revision"] = 2
        path.write_text(json.dumps(data))
    assert tables.main(argv) == 0
    err = capsys.readouterr().err
    assert "made by controller revision 2, whose results on this task changed: made again" \
        in err and "evaluation by 'reactdsl evaluate' adopted" not in err, err
    assert "planned again" in err
    assert json.loads(report.read_text())["summary"]["controller_revision"] == \
        json.loads(planner.read_text())["controller_revision"] == CONTROLLER_REVISION
    # a kept policy trained on such data is refused (never deleted)
    meta = tmp_path / "runs" / "lever" / "policy-seed0-quick" / "data" / "metadata.json"
    meta.write_text(meta.read_text().replace(f'"controller": {CONTROLLER_REVISION}',
                                             '"controller": 2'))
    report.unlink()
    with pytest.raises(SystemExit) as exc:
        tables.main(argv)
    assert exc.value.code == 2
    assert "trained on data of controller revision 2" in capsys.readouterr().err
    assert meta.is_file()


def test_masked_policies_get_their_own_reports_and_column_head(bench_script, tmp_path: Path,
                                                               capsys) -> None:
    tables = bench_script("tables")
    argv = ["lever", "--k", "1", "--trials", "1", "--episodes", "2", "--epochs", "1",
            "--max-steps", "3", "--no-rollout", "--no-planner", "--workers", "1", "--quiet",
            "--action-mask", "reachable", "--out", str(tmp_path / "out"),
            "--runs", str(tmp_path / "runs")]
    assert tables.main(argv) == 0
    assert "| lever (K = 1, quick, 2 episodes, 1 epochs, masked) |" in capsys.readouterr().out
    runs = tmp_path / "runs" / "lever"
    assert (runs / "policy-seed0-quick-masked" / "policy.zip").is_file()
    out = tmp_path / "out" / "lever"
    timed = json.loads((out / "policy-seed0-masked.json").read_text())
    assert timed["summary"]["train"]["action_mask"] == "reachable"
    assert timed["summary"]["train"]["observe_time"] is True
    assert not (out / "policy-seed0.json").exists()
    # without t (no lever frame moves: 'auto' leaves it out): reports and runs of their own
    assert tables.main([*argv, "--observe-time", "auto"]) == 0
    assert "| lever (K = 1, quick, 2 episodes, 1 epochs, masked, t not observed) |" in \
        capsys.readouterr().out
    assert (runs / "policy-seed0-quick-masked-untimed" / "policy.zip").is_file()
    pol = json.loads((out / "policy-seed0-masked-untimed.json").read_text())
    assert pol["summary"]["train"]["observe_time"] is False
    # a report under the timed name whose policy did not observe t is refused, not tabled
    (out / "policy-seed0-masked.json").write_text(json.dumps(pol))
    with pytest.raises(SystemExit) as exc:
        tables.main([*argv, "--kept-only"])
    assert exc.value.code == 2
    assert "made without t in the observation, asked with" in capsys.readouterr().err


def test_an_evaluation_made_by_hand_is_adopted(bench_script, tmp_path: Path, capsys) -> None:
    from typer.testing import CliRunner

    from reactdsl.cli import app

    tables = bench_script("tables")
    argv = ["lever", "--k", "1", "--trials", "1", "--episodes", "2", "--epochs", "1",
            "--max-steps", "3", "--no-rollout", "--no-planner", "--workers", "1", "--quiet",
            "--seed", "4", "--out", str(tmp_path / "out"), "--runs", str(tmp_path / "runs")]
    assert tables.main(argv) == 0
    report = tmp_path / "out" / "lever" / "policy-seed0.json"
    made = json.loads(report.read_text())
    report.unlink()
    run = tmp_path / "runs" / "lever" / "policy-seed0-quick"
    res = CliRunner().invoke(app, ["evaluate", str(ROOT / "tasks" / "lever.yaml"), "-p",
                                   str(run / "policy.zip"), "--trials", "1", "--seed", "4",
                                   "--no-rollout", "--workers", "1"])
    assert res.exit_code == 0, res.output
    capsys.readouterr()
    assert tables.main(argv) == 0
    assert "evaluation by 'reactdsl evaluate' adopted" in capsys.readouterr().err
    again = json.loads(report.read_text())
    assert again["trials"] == made["trials"] and again["summary"]["train"] == \
        made["summary"]["train"]
    # one written under another name (evaluate -o) is adopted as well
    hand = run / "evaluation-seed4-mine.json"
    (run / "evaluation-seed4-greedy.json").replace(hand)
    report.unlink()
    assert tables.main(argv) == 0
    assert "evaluation by 'reactdsl evaluate' adopted" in capsys.readouterr().err
    # another number of starts is not this protocol's evaluation: made again
    hand.write_text(hand.read_text().replace('"trials": 1,', '"trials": 2,'))
    report.unlink()
    assert tables.main(argv) == 0
    assert "evaluating 1 starts" in capsys.readouterr().err


def test_the_table_names_the_planners_starts_where_they_differ(bench_script) -> None:
    tables = bench_script("tables")
    stats = {"max": 1.0, "median": 1.0, "mean": 1.0, "min": 1.0}
    row = {"k": 1, "trials": 100, "preset": "bench", "success": stats,
           "execution_time_s": {k: 20.0 for k in stats}, "back_and_forth_per_episode": 0.5}
    planner = {"success_rate": 0.2, "trials": 10, "execution_time_s": 30.0,
               "planning_time_s": 9.0, "planning_cpu_s": 4.5, "planning_plus_execution_s": 39.0}
    out = tables.table({"a": {**row, "planner": planner},
                        "b": {**row, "planner": {**planner, "trials": 100}}})
    assert "| constraint planner | 20.0 % (10 starts) | 20.0 % |" in out
    assert "| planner planning (CPU s) | 4.50 | 4.50 |" in out


def test_a_roll_out_beyond_the_papers_gets_reports_of_its_own(bench_script, tmp_path: Path,
                                                              capsys) -> None:
    tables = bench_script("tables")
    argv = ["lever", "--k", "1", "--trials", "1", "--episodes", "2", "--epochs", "1",
            "--max-steps", "3", "--no-planner", "--workers", "1", "--quiet",
            "--out", str(tmp_path / "out"), "--runs", str(tmp_path / "runs")]
    assert tables.main([*argv, "--standstill", "1e-3", "--detours", "1"]) == 0
    assert "| lever (K = 1, quick, 2 episodes, 1 epochs, standstill 0.001, detours 1) |" in \
        capsys.readouterr().out
    out = tmp_path / "out" / "lever"
    report = out / "policy-seed0-standstill-detours1.json"
    cfg = json.loads(report.read_text())["summary"]["rollout_config"]
    assert (cfg["standstill"], cfg["detours"]) == (1e-3, [1])
    assert not (out / "policy-seed0.json").exists()
    # under the paper's roll-out's name it is refused, not tabled as the paper's
    (out / "policy-seed0.json").write_text(report.read_text())
    with pytest.raises(SystemExit) as exc:
        tables.main([*argv, "--kept-only", "--standstill", "0", "--detours", "none"])
    assert exc.value.code == 2
    assert "evaluated with another roll-out" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        tables.main([*argv, "--detours", "0"])
    assert exc.value.code == 2
    assert "expected decisions >= 1" in capsys.readouterr().err
