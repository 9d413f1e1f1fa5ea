"""The ``reactdsl`` command line: validate, info, --help (real entry point and CliRunner)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

from typer.testing import CliRunner

from reactdsl.cli import app

ROOT = Path(__file__).resolve().parents[2]
LEVER = "tasks/lever.yaml"
BAD = ROOT / "tests" / "fixtures" / "bad"


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    exe = Path(sys.executable).with_name("reactdsl")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "reactdsl.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, cwd=ROOT, timeout=120,
                          env={**os.environ, "COLUMNS": "80"})


def test_validate_lever_ok() -> None:
    r = cli("validate", LEVER)
    assert r.returncode == 0, r.stderr
    assert r.stdout == f"{LEVER}: ok\n"
    assert r.stderr == ""


def test_validate_quiet() -> None:
    r = cli("validate", "-q", LEVER)
    assert (r.returncode, r.stdout, r.stderr) == (0, "", "")


def test_validate_bad_exits_2() -> None:
    bad = "tests/fixtures/bad/unknown_key_top.yaml"
    r = cli("validate", bad)
    assert r.returncode == 2
    assert "Traceback" not in r.stdout + r.stderr
    assert r.stderr.splitlines() == [
        f"{bad}:18:1: grasp: unknown field 'grasp'; did you mean 'grasps'?",
        "1 of 1 file(s) invalid",
    ]


def test_validate_several_files_reports_all() -> None:
    files = ["tests/fixtures/bad/zero_axis.yaml", LEVER, "tests/fixtures/bad/unknown_key_deep.yaml"]
    r = cli("validate", *files)
    assert r.returncode == 2
    assert r.stdout.splitlines() == [f"{LEVER}: ok"]
    assert r.stderr.splitlines() == [
        f"{files[0]}:10:59: objects[0].joint.axis: axis must not be the zero vector",
        f"{files[2]}:15:22: objects[0].handles[0].xzy: unknown field 'xzy'; did you mean 'xyz'?",
        f"{files[2]}:18:14: objects[0].placements.open.qq: unknown field 'qq'; did you mean 'q'?",
        "2 of 3 file(s) invalid",
    ]


def test_validate_missing_file_no_traceback() -> None:
    r = cli("validate", "tasks/no_such_task.yaml")
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert r.stderr.splitlines()[0] == "tasks/no_such_task.yaml:1:1: no such file"


def test_validate_needs_a_file() -> None:
    r = cli("validate")
    assert r.returncode == 2  # click's usage error
    assert "Traceback" not in r.stderr


def test_help() -> None:
    for args in (["--help"], ["validate", "--help"], ["info", "--help"]):
        r = cli(*args)
        assert r.returncode == 0, (args, r.stderr)
        assert "Usage" in r.stdout
    top = cli("--help").stdout
    assert "validate" in top and "info" in top


def test_no_args_shows_help() -> None:
    r = cli()
    assert "Usage" in r.stdout + r.stderr
    assert "Traceback" not in r.stdout + r.stderr


def test_version() -> None:
    r = cli("--version")
    assert r.returncode == 0
    assert r.stdout.startswith("reactdsl ")


def test_info_shows_dof() -> None:
    r = cli("info", LEVER)
    assert r.returncode == 0, r.stderr
    assert "DoF" in r.stdout
    total = [line for line in r.stdout.splitlines() if "total" in line]
    assert total and re.search(r"\b7\b", total[0]), r.stdout  # 6 UR5 joints + 1 lever


def test_info_shows_kept_joints_modes_and_transitions() -> None:
    r = cli("info", LEVER)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert "  arm: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, " \
           "wrist_2_joint, wrist_3_joint" in lines
    at = lines.index("modes (3):")
    assert lines[at + 1:] == [
        "    0  lever=closed  [start]", "    1  lever=open  [goal]",
        "    2  lever=arm_hand-lever_grip", "transitions (2):",
        "  lever=closed  <->  lever=arm_hand-lever_grip",
        "  lever=open  <->  lever=arm_hand-lever_grip"]


def test_info_planar_base_dof() -> None:
    r = cli("info", "tests/fixtures/good/mobile.yaml")
    assert r.returncode == 0, r.stderr
    total = [line for line in r.stdout.splitlines() if "total" in line]
    assert total and re.search(r"\b9\b", total[0]), r.stdout  # 3 base + 4 arm + 2 objects


def test_info_on_bad_file_exits_2() -> None:
    bad = "tests/fixtures/bad/zero_axis.yaml"
    r = cli("info", bad)
    assert r.returncode == 2
    assert r.stderr.splitlines() == [
        f"{bad}:10:59: objects[0].joint.axis: axis must not be the zero vector"]


def test_cli_runner_in_process() -> None:
    runner = CliRunner()
    ok = runner.invoke(app, ["validate", str(ROOT / LEVER)])
    assert ok.exit_code == 0, ok.output
    bad = runner.invoke(app, ["validate", str(BAD / "duplicate_handles.yaml")])
    assert bad.exit_code == 2
    assert bad.exception is None or isinstance(bad.exception, SystemExit)
    info = runner.invoke(app, ["info", str(ROOT / LEVER)])
    assert info.exit_code == 0
    assert "DoF" in info.output
