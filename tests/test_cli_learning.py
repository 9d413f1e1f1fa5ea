"""``reactdsl train | run | evaluate`` end to end on a tiny budget, and their bad-input paths."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from reactdsl.cli import app
from reactdsl.control.revision import CONTROLLER_REVISION

ROOT = Path(__file__).resolve().parents[1]
LEVER = str(ROOT / "tasks" / "lever.yaml")
runner = CliRunner()


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("train")
    res = runner.invoke(app, ["train", LEVER, "--quick", "--episodes", "4", "--epochs", "2",
                              "--workers", "1", "-o", str(out / "run"), "--no-tensorboard"])
    assert res.exit_code == 0, res.output
    return out / "run"


def test_train_writes_a_policy_and_resumes(trained: Path) -> None:
    assert (trained / "policy.zip").is_file()
    info = json.loads((trained / "train.json").read_text())
    assert info["epochs"] == 2 and info["episodes"] == 4 and info["transitions"] > 0
    again = runner.invoke(app, ["train", LEVER, "--quick", "--episodes", "4", "--epochs", "2",
                                "--workers", "1", "-o", str(trained), "--no-tensorboard"])
    assert again.exit_code == 0, again.output
    resumed = json.loads((trained / "train.json").read_text())
    assert resumed["transitions"] == info["transitions"]
    # the report of a resumed run covers the whole run, not the last one ("data in 0 s")
    assert info["data_s"] > 0 and info["train_s"] > 0
    assert resumed["train_s"] == info["train_s"]  # the checkpoint's epoch history
    # data/meta.json sums every generation run's wall time; this one only found it complete
    assert info["data_s"] <= resumed["data_s"] < info["data_s"] + 1.0


def test_train_with_the_reachable_mask_stores_it_and_evaluate_applies_it(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from reactdsl.learn.policy import Policy

    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["train", LEVER, "--quick", "--episodes", "3", "--epochs", "1",
                              "--workers", "1", "--action-mask", "reachable",
                              "--no-tensorboard"])
    assert res.exit_code == 0, res.output
    run = tmp_path / "build" / "lever" / "policy-seed0-quick-masked"   # not the unmasked one
    policy = Policy.load(run / "policy.zip")
    assert policy.actions.mask is not None and policy.training["action_mask"] == "reachable"
    report = tmp_path / "e.json"
    res = runner.invoke(app, ["evaluate", LEVER, "--policy", str(run / "policy.zip"),
                              "--trials", "2", "--no-rollout", "--workers", "1",
                              "-o", str(report)])
    assert res.exit_code == 0, res.output
    assert json.loads(report.read_text())["trials"]
    bad = runner.invoke(app, ["train", LEVER, "--quick", "--action-mask", "some"])
    assert bad.exit_code == 2 and "action-mask" in bad.output


def test_run_writes_trajectory_and_picture(trained: Path, tmp_path: Path) -> None:
    traj = tmp_path / "t.npz"
    res = runner.invoke(app, ["run", LEVER, "--policy", str(trained / "policy.zip"),
                              "--no-rollout", "--seed", "1", "-t", str(traj)])
    assert res.exit_code in (0, 1), res.output  # 1: goal not reached by this untrained policy
    assert "modes: lever=closed" in res.output
    data = np.load(traj)
    assert data["q"].shape[1] == 7 and len(data["t"]) == len(data["mode"]) > 0
    assert traj.with_suffix(".png").stat().st_size > 1000


def test_run_replays_the_start_of_an_evaluation_trial(trained: Path, tmp_path: Path) -> None:
    from reactdsl.compiler import compile_task
    from reactdsl.env import TaskEnv

    env = TaskEnv(compile_task(LEVER, tmp_path / "lever"))
    starts = [env.sampler.sample(np.random.default_rng([1, i])).q for i in (0, 2)]
    assert np.abs(starts[0] - starts[1]).max() > 0.1
    res = runner.invoke(app, ["run", LEVER, "--policy", str(trained / "policy.zip"),
                              "--no-rollout", "--seed", "1", "--trial", "2"])
    assert res.exit_code in (0, 1), res.output
    # the first control step from rest moves q by ½ q̈ dt² at most (dt = 5 ms)
    first = np.load(trained / "run-seed1-trial2.npz")["q"][0]
    np.testing.assert_allclose(first, starts[1], atol=1e-3)


def test_evaluate_reports_json(trained: Path, tmp_path: Path) -> None:
    report = tmp_path / "e.json"
    res = runner.invoke(app, ["evaluate", LEVER, "--policy", str(trained / "policy.zip"),
                              "--trials", "2", "--workers", "1", "--no-rollout", "-o",
                              str(report)])
    assert res.exit_code == 0, res.output
    s = json.loads(report.read_text())["summary"]
    assert s["trials"] == 2 and 0.0 <= s["success_rate"] <= 1.0 and s["rollout"] is False
    # the wall time of every decision, against the decision period (1 Hz: 1 s)
    d = s["decide_s"]
    assert 0.0 < d["median"] <= d["p99"] <= d["max"] and d["period_s"] == 1.0
    assert "decision wall time median / max (s)" in res.output
    assert s["controller_revision"] == CONTROLLER_REVISION


def test_roll_out_workers_change_the_wall_time_not_the_result(trained: Path,
                                                              tmp_path: Path) -> None:
    common = ["evaluate", LEVER, "--policy", str(trained / "policy.zip"), "--trials", "1",
              "--workers", "1", "--rollout-actions", "2", "--rollout-steps", "2",
              "--detours", "1"]
    reports = []
    for w in ("1", "2"):
        report = tmp_path / f"e{w}.json"
        res = runner.invoke(app, [*common, "--rollout-workers", w, "-o", str(report)])
        assert res.exit_code == 0, res.output
        reports.append(json.loads(report.read_text()))
    one, two = ([{k: v for k, v in t.items() if k != "extra"} for t in r["trials"]]
                for r in reports)
    assert one == two and one[0]["decisions"] > 0
    res = runner.invoke(app, ["run", LEVER, "--policy", str(trained / "policy.zip"),
                              "--rollout-actions", "2", "--rollout-steps", "2", "--detours",
                              "none", "--rollout-workers", "2", "-t", str(tmp_path / "t.npz")])
    assert res.exit_code in (0, 1), res.output
    assert "decision wall time: median" in res.output and "(2 roll-out workers)" in res.output
    res = runner.invoke(app, [*common, "--rollout-workers", "0"])
    assert res.exit_code == 2 and "rollout-workers" in res.output


def test_an_interrupted_evaluation_resumes_with_the_trials_it_had(trained: Path,
                                                                 tmp_path: Path) -> None:
    from reactdsl.learn.journal import journal_path

    common = ["evaluate", LEVER, "--policy", str(trained / "policy.zip"), "--trials", "3",
              "--workers", "1", "--no-rollout"]
    full = tmp_path / "full.json"
    res = runner.invoke(app, [*common, "-o", str(full)])
    assert res.exit_code == 0, res.output
    assert not journal_path(full).exists()  # removed once the report is written
    # what a run killed after its first two trials leaves: the journal, no report
    from reactdsl.learn.evaluate import evaluate

    part = tmp_path / "part.json"
    evaluate(LEVER, trained / "policy.zip", trials=3, rollout=_greedy(), workers=1,
             progress=False, journal=journal_path(part))
    lines = journal_path(part).read_text().splitlines()
    assert len(lines) == 4  # the header and three trials
    journal_path(part).write_text("\n".join(lines[:3]) + "\n")
    res = runner.invoke(app, [*common, "-o", str(part)])
    assert res.exit_code == 0, res.output
    assert "resuming: 2 of 3 trials kept" in res.output
    a, b = json.loads(full.read_text()), json.loads(part.read_text())
    assert a["trials"] == b["trials"] and b["summary"]["resumed_trials"] == 2
    assert not journal_path(part).exists()
    # a journal line that is not a trial of this evaluation: exit 2, not a traceback
    journal_path(part).write_text("\n".join([lines[0], "{\"i\": 99}", lines[1]]) + "\n")
    res = runner.invoke(app, [*common, "-o", str(part)])
    assert res.exit_code == 2 and "not a trial record" in res.output, res.output


def _greedy():
    from reactdsl.learn.policy import RolloutConfig

    return RolloutConfig(enabled=False)


def test_evaluate_takes_the_rollout_size_from_the_command_line(trained: Path,
                                                              tmp_path: Path) -> None:
    report = tmp_path / "e.json"
    res = runner.invoke(app, ["evaluate", LEVER, "--policy", str(trained / "policy.zip"),
                              "--trials", "1", "--workers", "1", "--rollout-actions", "2",
                              "--rollout-steps", "3", "--avoid-repeats", "-o", str(report)])
    assert res.exit_code == 0, res.output
    assert "top 2 x 3 decisions" in res.output and "avoiding repeats" in res.output
    s = json.loads(report.read_text())["summary"]
    assert s["rollout_config"] == {"enabled": True, "actions": 2, "steps": 3,
                                   "avoid_repeats": True, "standstill": 1e-3,
                                   "detours": [1, 3]}
    res = runner.invoke(app, ["evaluate", LEVER, "--policy", str(trained / "policy.zip"),
                              "--rollout-steps", "0"])
    assert res.exit_code == 2
    res = runner.invoke(app, ["evaluate", LEVER, "--policy", str(trained / "policy.zip"),
                              "--trials", "1", "--workers", "1", "--rollout-actions", "2",
                              "--standstill", "1e-3", "--detours", "1,3", "-o", str(report)])
    assert res.exit_code == 0, res.output
    assert "standstill 0.001, detours 1,3" in res.output
    s = json.loads(report.read_text())["summary"]
    assert (s["rollout_config"]["standstill"], s["rollout_config"]["detours"]) == (1e-3, [1, 3])
    for bad in ("1,x", "0", ""):
        res = runner.invoke(app, ["evaluate", LEVER, "--policy", str(trained / "policy.zip"),
                                  "--detours", bad])
        assert res.exit_code == 2 and "expected decisions >= 1" in res.output, res.output


def test_bad_policy_file_is_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "p.zip"
    bad.write_text("not a zip")
    for cmd in (["run", LEVER, "--policy", str(bad)],
                ["evaluate", LEVER, "--policy", str(bad), "--trials", "1"]):
        res = runner.invoke(app, cmd)
        assert res.exit_code == 2
        assert "not a reactdsl policy file" in res.output
        assert "Traceback" not in res.output


def test_policy_json_that_is_a_list_is_exit_2(tmp_path: Path) -> None:
    """It used to end in an AttributeError traceback (issue 14)."""
    import zipfile

    bad = tmp_path / "p.zip"
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("policy.json", "[{\"format\": 2}]")
    for cmd in (["run", LEVER, "--policy", str(bad)],
                ["evaluate", LEVER, "--policy", str(bad), "--trials", "1"],
                ["convert-policy", str(bad), "-o", str(tmp_path / "c.zip")]):
        res = runner.invoke(app, cmd)
        assert res.exit_code == 2, res.output
        assert "Traceback" not in res.output and "AttributeError" not in res.output
        assert "p.zip" in res.output


def test_bad_start_file_is_exit_2(trained: Path, tmp_path: Path) -> None:
    start = tmp_path / "start.yaml"
    start.write_text("q: {arm/no_such_joint: 1.0}\n")
    res = runner.invoke(app, ["run", LEVER, "--policy", str(trained / "policy.zip"),
                              "--start", str(start)])
    assert res.exit_code == 2
    assert "q.arm/no_such_joint: no such coordinate" in res.output


def test_policy_of_another_task_is_exit_2(trained: Path) -> None:
    res = runner.invoke(app, ["evaluate", str(ROOT / "tasks" / "dual.yaml"), "--policy",
                              str(trained / "policy.zip"), "--trials", "1"])
    assert res.exit_code == 2
    assert "trained on task 'lever'" in res.output


def test_invalid_task_is_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nrobots: 3\n")
    res = runner.invoke(app, ["train", str(bad), "--quick", "-o", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "bad.yaml:" in res.output
    assert not (tmp_path / "o").exists()


def test_train_into_a_folder_of_other_files_is_exit_2(tmp_path: Path, monkeypatch) -> None:
    """``train -o .`` in a project: refused before any work, nothing written; an earlier
    run's folder and an empty one are run folders."""
    from reactdsl.cli_learning import _run_folder

    (tmp_path / "README.md").write_text("mine\n")
    monkeypatch.chdir(tmp_path)
    for out in (".", str(tmp_path)):
        res = runner.invoke(app, ["train", LEVER, "--quick", "-o", out])
        assert res.exit_code == 2, res.output
        assert "is not a run folder of 'reactdsl train'" in res.output
        assert "'README.md'" in res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["README.md"]
    (tmp_path / "empty").mkdir()
    (tmp_path / "earlier" / "data").mkdir(parents=True)
    for ok in ("empty", "earlier", "missing"):
        _run_folder(tmp_path / ok)  # no exit


FIXTURES = ROOT / "tests" / "fixtures" / "policies"


@pytest.mark.parametrize("name", ["sb3-payload.zip", "v2-with-data.zip", "pickled-npy.zip"])
def test_crafted_policy_runs_nothing_and_is_exit_2(name: str, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    marker = tmp_path / "pwned"
    monkeypatch.setenv("REACTDSL_PWNED", str(marker))
    for cmd in (["run", LEVER, "--policy", str(FIXTURES / name), "-t", str(tmp_path / "t.npz")],
                ["evaluate", LEVER, "--policy", str(FIXTURES / name), "--trials", "1",
                 "--workers", "1", "-o", str(tmp_path / "e.json")]):
        res = runner.invoke(app, cmd)
        assert res.exit_code == 2, res.output
        assert "Traceback" not in res.output and res.exception is None or \
            isinstance(res.exception, SystemExit)
        assert not marker.exists()
    assert not (tmp_path / "t.npz").exists() and not (tmp_path / "e.json").exists()


def test_run_names_the_pair_that_blocks_a_stalled_controller(tmp_path: Path) -> None:
    """A lever behind a tall wall (tests/fixtures/good/stall_wall.yaml) and a policy whose
    head always picks the grasp: the grasp controller stalls at the wall's margin and
    ``run`` says which pair holds it."""
    import torch

    from reactdsl.learn.dqn.network import DuelingHead
    from reactdsl.learn.policy import Policy

    task = str(ROOT / "tests" / "fixtures" / "good" / "stall_wall.yaml")
    res = runner.invoke(app, ["train", task, "--quick", "--episodes", "2", "--epochs", "1",
                              "--workers", "1", "-o", str(tmp_path / "run"),
                              "--no-tensorboard"])
    assert res.exit_code == 0, res.output
    path = tmp_path / "run" / "policy.zip"
    pol = Policy.load(path)
    grasp = list(pol.actions.modes).index("lever=arm_hand-lever_grip")
    for net in (pol.model.q_net, pol.model.q_net_target):
        for m in net.modules():
            if isinstance(m, DuelingHead):
                with torch.no_grad():
                    m.advantage.weight.zero_()
                    m.advantage.bias.zero_()
                    m.advantage.bias[grasp] = 1.0
    pol.save(path)
    res = runner.invoke(app, ["run", task, "--policy", str(path), "--no-rollout",
                              "-t", str(tmp_path / "t.npz"), "--html", str(tmp_path / "r.html")])
    assert res.exit_code == 1, res.output
    assert "goal NOT reached" in res.output
    line = next(s for s in res.output.splitlines() if s.startswith("stalled since"))
    assert "controller to lever=arm_hand-lever_grip at rest" in line
    assert "blocked by collision arm/" in line and " x wall at 0.020" in line, line
    page = (tmp_path / "r.html").read_text()  # the replay's timeline marks the stall
    assert '"kind":"stall"' in page and "blocked by collision arm/" in page
    report = tmp_path / "e.json"
    res = runner.invoke(app, ["evaluate", task, "--policy", str(path), "--trials", "1",
                              "--workers", "1", "--no-rollout", "-o", str(report)])
    assert res.exit_code == 0, res.output
    assert "stalled failures" in res.output and "x wall" in res.output
    ev = json.loads(report.read_text())
    assert ev["summary"]["stalled_trials"] == 1
    assert ev["summary"]["stalled_by"][0]["blocker"].endswith(" x wall")
    stall = ev["trials"][0]["stall"]
    assert stall["target"] == "to lever=arm_hand-lever_grip" and stall["unmet"]
    assert any(b["kind"] == "collision" for b in stall["blockers"])
