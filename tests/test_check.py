"""``reactdsl check``: acceptance per mode, colliding pairs named, blocked grasps named."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from reactdsl.check import check_task
from reactdsl.cli import app
from reactdsl.compiler import compile_task

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "tests" / "fixtures" / "good" / "check_problems.yaml"


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory):
    compiled = compile_task(PROBLEMS, tmp_path_factory.mktemp("check") / "cp")
    return check_task(compiled, samples=5, tries=40, seed=0)


def test_a_start_inside_an_obstacle_names_the_pair(report) -> None:
    start = report.modes[0]
    assert start.label == "box=on_table"
    # every candidate that met the constraints had the box inside the post
    assert start.accepted == 0 and start.tries == 40 and start.feasible >= 20
    assert start.collisions.most_common(1)[0] == (("box", "post"), start.feasible)
    assert ("box", "post") in {p for p, _ in report.start_collisions}
    assert [m.label for m in report.unsampled] == ["box=on_table", "box=deep"]


def test_a_grasp_inside_the_wrist_is_blocked_by_the_grippers_own_bodies(report) -> None:
    states = {(s.obj, s.state): s for s in report.states}
    deep = states[("box", "deep")]
    assert deep.kind == "grasp"
    blocked = {b for p, _ in deep.blocked_by_own() for b in p} - {"box"}
    assert "arm/wrist_2_link" in blocked
    assert states[("box", "top")].blocked_by_own() == []
    assert states[("box", "on_shelf")].collisions == {}
    assert report.modes[1].accepted == 5 and report.modes[2].accepted == 5


def test_cli_check(tmp_path: Path) -> None:
    out = tmp_path / "report.json"
    res = CliRunner().invoke(app, ["check", str(PROBLEMS), "-o", str(tmp_path / "cp"), "-n", "3",
                                   "--tries", "30", "--json", str(out)])
    assert res.exit_code == 1, res.output
    assert "Traceback" not in res.output
    line = next(x for x in res.output.splitlines() if x.startswith("  mode 0 "))
    assert line.startswith("  mode 0 (box=on_table): 0/30 accepted (0 %), ")
    n = int(line.split(", ")[1].split()[0])
    assert n >= 15 and f"; colliding: box x post ({n}/{n})" in line
    assert "grasp 'deep' is blocked by the gripper's own collision bodies (" in res.output
    assert "2 mode(s) without a valid state in 30 tries: box=on_table; box=deep" in res.output
    data = json.loads(out.read_text())
    assert [m["accepted"] for m in data["modes"]][:2] == [0, 3]
    ok = CliRunner().invoke(app, ["check", str(ROOT / "tasks" / "lever.yaml"), "-o",
                                  str(tmp_path / "lever"), "-n", "2", "--tries", "50"])
    assert ok.exit_code == 0, ok.output
    assert ok.output.strip().endswith("every mode has valid states")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nrobots: []\n")
    res = CliRunner().invoke(app, ["check", str(bad)])
    assert res.exit_code == 2 and "Traceback" not in res.output
