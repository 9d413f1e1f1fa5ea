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


@pytest.mark.parametrize("where", ["obstacle", "object"])
def test_mesh_on_an_object_or_obstacle_is_refused_at_validation(where: str, tmp_path: Path) -> None:
    (tmp_path / "wall.stl").write_text("solid wall\nendsolid wall\n")
    box = {"obstacle": "{box: [0.04, 0.6, 0.2]", "object": "{box: [0.03, 0.03, 0.3]"}[where]
    text = LEVER_TEXT.replace(box, "{mesh: {file: wall.stl}", 1)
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


VALIDATE = ["validate", str(ROOT / "tasks" / "lever.yaml")]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


@pytest.fixture(scope="module")
def validate_s() -> float:
    """Wall time of an uninterrupted ``reactdsl validate`` here and now (the shorter of two):
    the interrupt points below are fractions of it, so a loaded machine moves them along."""
    times = []
    for _ in range(2):
        t0 = time.perf_counter()
        r = subprocess.run([*_exe(), *VALIDATE], capture_output=True, env=ENV, timeout=120)
        times.append(time.perf_counter() - t0)
        assert r.returncode == 0, r.stderr
    return min(times)


@pytest.fixture(scope="module")
def python_s() -> float:
    """Wall time of the interpreter's own start-up here and now (``site`` and the .pth files;
    the longer of three): before it ends, a Ctrl-C is Python's to report."""
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], capture_output=True, env=ENV, timeout=60)
        times.append(time.perf_counter() - t0)
    return max(times)


@pytest.mark.parametrize("fraction", [0.1, 0.2, 0.35, 0.5, 0.65, 0.8, 0.9, 0.97, 1.05, 1.3])
def test_sigint_during_start_up_is_one_line(fraction: float, validate_s: float,
                                            python_s: float) -> None:
    """A Ctrl-C anywhere in ``reactdsl validate`` (start-up, reading the file, printing, the
    interpreter's shutdown): one line ``interrupted`` and exit code 130, or, after the work,
    exit code 0 with the work's output. Out of reach: Python's own start-up before
    ``reactdsl/__init__`` runs (``site`` and the environment's ``.pth`` files, ~10-40 ms on
    this machine), where Python prints its own ``KeyboardInterrupt``: the signal waits at
    least 1.5 times the interpreter's start-up measured now (on a loaded machine 0.1 of
    ``validate`` once fell inside it)."""
    proc = subprocess.Popen([*_exe(), *VALIDATE], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=ENV, text=True)
    time.sleep(max(fraction * validate_s, 1.5 * python_s))
    proc.send_signal(signal.SIGINT)
    out, errs = proc.communicate(timeout=60)
    assert "Traceback" not in errs, errs
    if proc.returncode == 0:
        assert out.strip().endswith(": ok") and not errs.strip(), (out, errs)
        return
    assert proc.returncode == 130, (proc.returncode, out, errs)
    assert errs.strip().splitlines()[-1:] == ["interrupted"], (out, errs)


SIGINT_INSIDE = """
import os, signal, sys
import reactdsl.cli as cli
real = cli.load_task
def load_task(path):  # a real Ctrl-C arrives while the task file is being read
    os.kill(os.getpid(), signal.SIGINT)
    return real(path)
cli.load_task = load_task
sys.argv = ["reactdsl", *sys.argv[1:]]
cli.main()
"""


def test_sigint_inside_a_command_is_one_line() -> None:
    """The gap the timed test above hit only by chance (~1 in 15 points near the end of the
    work): typer turns a ``KeyboardInterrupt`` inside a command into a silent ``Exit(130)``;
    it used to exit 130 with no output at all."""
    r = subprocess.run([sys.executable, "-c", SIGINT_INSIDE, *VALIDATE], capture_output=True,
                       text=True, env=ENV, timeout=120)
    assert "Traceback" not in r.stderr, r.stderr
    assert (r.returncode, r.stdout, r.stderr) == (130, "", "interrupted\n")


@pytest.mark.parametrize("how", ["module", "cli-module"])
def test_python_dash_m(how: str) -> None:
    """``python -m reactdsl`` runs the command line (there was no ``__main__``), and ``python
    -m reactdsl.cli`` knows every command (it used to register them on a copy of the module:
    'No such command run')."""
    mod = {"module": "reactdsl", "cli-module": "reactdsl.cli"}[how]
    r = subprocess.run([sys.executable, "-m", mod, *VALIDATE], capture_output=True, text=True,
                       env=ENV, timeout=120)
    assert (r.returncode, r.stderr) == (0, ""), r.stderr
    assert r.stdout.strip().endswith("lever.yaml: ok")
    r = subprocess.run([sys.executable, "-m", mod, "run", "--help"], capture_output=True,
                       text=True, env=ENV, timeout=120)
    assert r.returncode == 0 and "--policy" in r.stdout, r.stdout + r.stderr
