"""``reactdsl evaluate --disturb … --html-failures`` and ``run --html`` end to end, on a lever
with an 8 s horizon and a tiny untrained policy (the plumbing is under test, not the policy)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from reactdsl.cli import app

ROOT = Path(__file__).resolve().parents[3]
runner = CliRunner()


@pytest.fixture(scope="module")
def short(tmp_path_factory) -> tuple[Path, Path]:
    """(task file, policy file) of the lever with ``learning.horizon_s: 8``."""
    d = tmp_path_factory.mktemp("short")
    task = d / "lever8.yaml"
    task.write_text((ROOT / "tasks" / "lever.yaml").read_text() + "learning: {horizon_s: 8}\n")
    res = runner.invoke(app, ["train", str(task), "--quick", "--episodes", "4", "--epochs", "2",
                              "--workers", "1", "-o", str(d / "run"), "--no-tensorboard"])
    assert res.exit_code == 0, res.output
    return task, d / "run" / "policy.zip"


def test_evaluate_under_every_disturbance(short, tmp_path: Path) -> None:
    task, policy = short
    report, pages = tmp_path / "r.json", tmp_path / "pages"
    res = runner.invoke(app, ["evaluate", str(task), "--policy", str(policy), "--trials", "1",
                              "--workers", "1", "--no-rollout", "--disturb", "drop",
                              "--disturb", "obstacle", "--disturb", "push", "--pushes", "2",
                              "--html-failures", str(pages), "-o", str(report)])
    assert res.exit_code == 0, res.output
    rep = json.loads(report.read_text())
    runs = rep["summary"]
    assert list(runs) == ["undisturbed", "drop", "obstacle", "push"]
    for name, r in runs.items():
        assert r["trials"] == 1 and 0.0 <= r["success_rate"] <= 1.0
        assert r["max_violation"] >= 0 and r["min_clearance_m"] < 1.0, name
    assert "drop_to_regrasp_s" in runs["drop"] and runs["push"]["pushes"] <= 2
    assert rep["settings"]["pushes"] == 2
    assert rep["settings"]["obstacle_placement"] == "clear_path"  # the default
    assert runs["obstacle"]["trials_with_path_rejections"] >= \
        runs["obstacle"]["never_placed_because_blocked"] >= 0
    for name, trials in rep["per_trial"].items():
        kind = "none" if name == "undisturbed" else name
        page = pages / f"trial000-{kind}.html"
        assert page.is_file() == (not trials[0]["success"]), name
    assert "min clearance" in res.output and "report:" in res.output
    # each run kept a journal while it went (learn.journal); the report written, none is left
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pages", "r.json"]


def test_run_writes_replay_and_pictures(short, tmp_path: Path) -> None:
    task, policy = short
    html = tmp_path / "run.html"
    res = runner.invoke(app, ["run", str(task), "--policy", str(policy), "--no-rollout",
                              "-t", str(tmp_path / "t.npz"), "--html", str(html)])
    assert res.exit_code in (0, 1), res.output
    assert html.stat().st_size > 100_000 and "MeshCat" in html.read_text()
    for pic in ("run-timeline.png", "run-modes.png"):
        assert (tmp_path / pic).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", pic


def test_bad_disturbance_is_exit_2(short) -> None:
    task, policy = short
    res = runner.invoke(app, ["evaluate", str(task), "--policy", str(policy),
                              "--disturb", "earthquake"])
    assert res.exit_code == 2 and "earthquake" in res.output
    res = runner.invoke(app, ["evaluate", str(task), "--policy", str(policy),
                              "--disturb", "obstacle", "--obstacle-placement", "nowhere"])
    assert res.exit_code == 2 and "nowhere" in res.output
