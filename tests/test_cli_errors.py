"""Inputs that used to end in a traceback now end in one message and exit code 2 (issue 14)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from reactdsl.cli import app

ROOT = Path(__file__).resolve().parents[1]
LEVER_TEXT = (ROOT / "tasks" / "lever.yaml").read_text()
runner = CliRunner()

PLANAR_URDF = """<?xml version="1.0"?>
<robot name="slider">
  <link name="base"/>
  <link name="carriage"/>
  <link name="tool"/>
  <joint name="slide" type="planar"><parent link="base"/><child link="carriage"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="turn" type="revolute"><parent link="carriage"/><child link="tool"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def _clean(res) -> None:
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    assert res.exception is None or isinstance(res.exception, SystemExit)


def _task(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "task.yaml"
    path.write_text(text)
    return path


def test_lone_surrogate_description_compile(tmp_path: Path) -> None:
    text = "\n".join('description: "\\ud800"' if line.startswith("description:") else line
                     for line in LEVER_TEXT.splitlines())
    res = runner.invoke(app, ["compile", str(_task(tmp_path, text)), "-o", str(tmp_path / "b")])
    _clean(res)
    assert "task.yaml:6:14: description:" in res.output and "surrogate" in res.output
    assert not (tmp_path / "b").exists()


def test_mesh_on_an_obstacle_is_refused_at_validation(tmp_path: Path) -> None:
    (tmp_path / "wall.stl").write_text("solid wall\nendsolid wall\n")
    text = LEVER_TEXT.replace("{box: [0.04, 0.6, 0.2]", "{mesh: {file: wall.stl}", 1)
    assert text != LEVER_TEXT
    path = _task(tmp_path, text)
    line = text[: text.index("mesh:")].count("\n") + 1
    for cmd in (["validate", str(path)], ["compile", str(path), "-o", str(tmp_path / "b")]):
        res = runner.invoke(app, cmd)
        _clean(res)
        assert f"task.yaml:{line}:" in res.output and "mesh geometry on objects and " \
            "obstacles is not supported" in res.output


def test_urdf_with_a_planar_joint(tmp_path: Path) -> None:
    (tmp_path / "slider.urdf").write_text(PLANAR_URDF)
    text = """name: slider
robots:
  - name: s
    urdf: {path: slider.urdf}
    grippers: [{name: hand, frame: tool}]
objects:
  - name: lever
    joint: {type: revolute, xyz: [0.45, 0.15, 0.1], axis: [0, 1, 0], limits: [-1.2, 1.2]}
    handles: [{name: grip, xyz: [0, 0, 0.28]}]
    placements: {closed: {q: [-0.6]}, open: {q: [0.6]}}
grasps:
  - {gripper: s/hand, handle: lever/grip}
start: {mode: {lever: closed}}
goal: {mode: {lever: open}}
"""
    res = runner.invoke(app, ["compile", str(_task(tmp_path, text)), "-o", str(tmp_path / "b")])
    _clean(res)
    assert "task.yaml:4:" in res.output and "joint 'slide' of slider.urdf is planar" in res.output


@pytest.mark.parametrize("where", ["file", "below-a-file", "proc"])
def test_compile_output_that_cannot_be_a_folder(where: str, tmp_path: Path) -> None:
    task = _task(tmp_path, LEVER_TEXT)
    (tmp_path / "afile").write_text("x")
    out = {"file": tmp_path / "afile", "below-a-file": tmp_path / "afile" / "sub",
           "proc": Path("/proc/reactdsl-no-such/dir")}[where]
    res = runner.invoke(app, ["compile", str(task), "-o", str(out)])
    _clean(res)
    assert ("afile" in res.output or "/proc/reactdsl-no-such" in res.output) and \
        ("error:" in res.output or "is a file" in res.output)


def test_unwritable_outputs_of_graph_and_schema(tmp_path: Path) -> None:
    task = _task(tmp_path, LEVER_TEXT)
    _clean(runner.invoke(app, ["graph", str(task), "-o", "/proc/reactdsl-no/g.svg"]))
    _clean(runner.invoke(app, ["schema", "-o", "/proc/reactdsl-no/s.json"]))


def _exe() -> list[str]:
    exe = Path(sys.executable).with_name("reactdsl")
    assert exe.exists(), "the console script is needed: the start-up guard keys on its name"
    return [str(exe)]


@pytest.mark.parametrize("delay", [0.3, 0.45, 0.6, 0.8, 1.0])
def test_sigint_during_start_up_is_one_line(delay: float, tmp_path: Path) -> None:
    """From reactdsl's first import on (the interpreter's own site import, the first ~0.15 s
    here, is before any reactdsl code and out of its reach). Known gap, not covered here: a
    signal landing ~1.1-1.3 s in (as validate finishes, quiet machine) has exited 130 with
    no line (issue 14's note)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([*_exe(), "validate", str(ROOT / "tasks" / "lever.yaml")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    out, errs = proc.communicate(timeout=60)
    assert "Traceback" not in errs, errs
    if out.strip().endswith(": ok") and not errs.strip():
        # the command had finished (a quiet machine is done before the later delays): the
        # signal met the interpreter's shutdown, after the work, with nothing to report
        assert proc.returncode in (0, 130, -signal.SIGINT), proc.returncode
        return
    assert proc.returncode in (0, 130), (proc.returncode, errs)
    if proc.returncode == 130:
        assert errs.strip().splitlines()[-1] == "interrupted"
