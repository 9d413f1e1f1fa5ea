"""Training presets: the paper's settings as written, the task file's values win, and
``reactdsl train --preset`` on a tiny budget."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from reactdsl.cli import app
from reactdsl.learn.presets import BENCH, PAPER, PRESETS, QUICK
from reactdsl.spec import load_task
from reactdsl.spec.learning import LearningSpec

ROOT = Path(__file__).resolve().parents[2]
LEVER = str(ROOT / "tasks" / "lever.yaml")
runner = CliRunner()


def test_paper_preset_is_section_v_a() -> None:
    assert (PAPER.random_targets, PAPER.episodes, PAPER.max_steps, PAPER.repeat) == \
        (20, 10_000, 1000, (0, 10))
    assert (PAPER.gamma, PAPER.learning_rate, PAPER.batch_size, PAPER.epochs) == \
        (0.95, 1e-4, 320, 100)
    assert PAPER.observe_time == "always"  # the paper's observation has t on every task
    d = LearningSpec()   # the spec's defaults are the paper's too
    assert (d.episodes, d.max_steps, list(d.repeat), d.gamma, d.learning_rate, d.batch_size,
            d.epochs, d.decision_hz) == (10_000, 1000, [0, 10], 0.95, 1e-4, 320, 100, 1.0)
    assert PRESETS["quick"] is QUICK and QUICK.name == "quick"


def test_bench_preset_runs_cover_a_mode_switch() -> None:
    # a switch from a random state of its source mode takes 3-5 decisions on dual and pr2
    # (docs/results.md, issue 11): the longest run of one action must cover it
    assert PRESETS["bench"] is BENCH and BENCH.name == "bench"
    assert 1 + BENCH.repeat[1] >= 5 and BENCH.max_steps >= 5 * (1 + BENCH.repeat[1])
    assert (BENCH.batch_size, BENCH.learning_rate, BENCH.random_targets) == \
        (QUICK.batch_size, QUICK.learning_rate, QUICK.random_targets)


def test_values_the_task_file_sets_win_over_the_preset() -> None:
    task = load_task(ROOT / "tests" / "fixtures" / "good" / "mobile.yaml")
    mine = PAPER.for_task(task)
    assert mine.episodes is None and mine.max_steps is None and mine.gamma is None
    assert mine.epochs is None and mine.learning_rate is None
    lever = load_task(LEVER)               # sets no learning: the preset applies whole
    assert PAPER.for_task(lever) == PAPER


def test_train_paper_preset_tiny(tmp_path: Path) -> None:
    from reactdsl.learn.train import train

    res = train(LEVER, out_dir=tmp_path / "run", preset=PAPER, workers=1, progress=False,
                tensorboard=False, overrides={"episodes": 1, "max_steps": 2, "epochs": 1},
                say=lambda m: None)
    info = json.loads((tmp_path / "run" / "train.json").read_text())
    p = info["preset"]
    assert p["name"] == "paper" and p["batch_size"] == 320 and p["learning_rate"] == 1e-4
    assert p["random_targets"] == 20 and p["max_steps"] == 2 and p["episodes"] == 1
    assert res.epochs == 1 and 0 < res.transitions <= 2      # one episode of ≤ 2 decisions
    # the lever's frames do not move, yet the paper preset keeps t in the observation
    from reactdsl.learn.data import read_metadata
    from reactdsl.learn.policy import Policy

    assert info["observe_time"] is True and Policy.load(res.policy).observes_time
    assert "time" not in read_metadata(tmp_path / "run" / "data")["env"]


def test_observe_time_on_the_command_line(tmp_path: Path) -> None:
    from reactdsl.learn.policy import Policy

    res = runner.invoke(app, ["train", LEVER, "--quick", "--episodes", "1", "--epochs", "1",
                              "--workers", "1", "--observe-time", "auto", "--no-tensorboard",
                              "-o", str(tmp_path / "run")])
    assert res.exit_code == 0, res.output
    assert "t not observed" in res.output  # no lever frame moves
    assert not Policy.load(tmp_path / "run" / "policy.zip").observes_time
    res = runner.invoke(app, ["train", LEVER, "--observe-time", "sometimes"])
    assert res.exit_code == 2 and "sometimes" in res.output


def test_preset_errors_exit_2() -> None:
    res = runner.invoke(app, ["train", LEVER, "--preset", "slow"])
    assert res.exit_code == 2 and "unknown preset 'slow'" in res.output
    res = runner.invoke(app, ["train", LEVER, "--quick", "--preset", "paper"])
    assert res.exit_code == 2 and "contradicts" in res.output
