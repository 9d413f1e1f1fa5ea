"""Interrupts lose nothing and leave nothing behind: a killed compile or train reruns to the
result of an uninterrupted run, and no process outlives its driver (issue 14).

The train test takes a few minutes: ``REACTDSL_KILL_TRAIN=1`` runs it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
LEVER = ROOT / "tasks" / "lever.yaml"
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
CLI = [sys.executable, "-c", "from reactdsl.cli import main; main()"]


def _ppids() -> dict[int, int]:
    out = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()
            if fields[0] != "Z":
                out[int(d.name)] = int(fields[1])
    return out


def descendants(pid: int) -> set[int]:
    """Living (non-zombie) descendants of ``pid``."""
    parents = _ppids()
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parents.items() if pp in frontier} - found
        found |= frontier
    return found


def alive(pids: set[int]) -> set[int]:
    return pids & set(_ppids())


def wait_gone(pids: set[int], timeout: float) -> set[int]:
    end = time.time() + timeout
    while alive(pids) and time.time() < end:
        time.sleep(0.2)
    return alive(pids)


pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


DRIVER = """
import sys, time
from pathlib import Path
from reactdsl.compiler import compile_task
from reactdsl.env import ActionSet
from reactdsl.learn.data.config import GenerationConfig
from reactdsl.learn.data.executors import WorkerSpec, run_local
compiled = compile_task({task!r}, {build!r})
actions = ActionSet.from_task(compiled, 0, 2)
cfg = GenerationConfig(episodes=8000, max_steps=50, repeat=(0, 0), seed=0,
                       episodes_per_shard=2000)  # long shards: the workers stay busy
spec = WorkerSpec({task!r}, {build!r}, actions.to_json(), cfg.to_json())
for event in run_local(spec, [0, 1, 2, 3], 2):
    print("running", flush=True)
    time.sleep(3600)
"""


def test_data_workers_die_with_a_killed_driver(tmp_path: Path) -> None:
    code = DRIVER.format(task=str(LEVER), build=str(tmp_path / "build"))
    driver = subprocess.Popen([sys.executable, "-c", code], env=ENV, stdout=subprocess.PIPE,
                              text=True)
    try:
        assert driver.stdout.readline().strip() == "running"
        kids = descendants(driver.pid)
        assert len(kids) >= 3  # two workers and the resource tracker
    finally:
        driver.kill()  # SIGKILL: no handler, no clean-up of its own
        driver.wait()
    left = wait_gone(kids, timeout=20)
    assert not left, f"processes outlived the killed driver: {left}"


def _compile(out: Path) -> subprocess.Popen:
    return subprocess.Popen([*CLI, "compile", str(LEVER), "-o", str(out)], env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _library(out: Path) -> tuple[str, str, str]:
    m = json.loads((out / "manifest.json").read_text())
    return m["key"], m["library_sha256"], (out / "graph.json").read_text()


def test_killed_compiles_rerun_to_the_same_library(tmp_path: Path) -> None:
    ref = tmp_path / "ref"
    assert _compile(ref).wait(timeout=300) == 0
    rng = np.random.default_rng(14)
    out = tmp_path / "out"
    for delay in rng.uniform(0.8, 3.0, 3):
        p = _compile(out)
        time.sleep(delay)
        kids = descendants(p.pid)
        p.send_signal(signal.SIGKILL)
        p.wait()
        assert not wait_gone(kids, timeout=60)  # gcc, if it ran, finishes on its own
    p = _compile(out)
    _, errs = p.communicate(timeout=300)
    assert p.returncode == 0, errs
    assert _library(out) == _library(ref)
    assert not [q.name for q in out.iterdir() if q.name.startswith((".tmp-", ".trash-"))]


def _train(out: Path) -> subprocess.Popen:
    return subprocess.Popen([*CLI, "train", str(LEVER), "--quick", "--episodes", "20",
                             "--epochs", "4", "--workers", "2", "-o", str(out),
                             "--no-tensorboard"], env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _weights(policy: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(policy) as z:
        return {n: z.read(n) for n in z.namelist() if n.startswith("arrays/")}


@pytest.mark.skipif(not os.environ.get("REACTDSL_KILL_TRAIN"),
                    reason="minutes long: REACTDSL_KILL_TRAIN=1")
def test_killed_train_resumes_to_the_same_policy(tmp_path: Path) -> None:
    ref = tmp_path / "ref"
    p = _train(ref)
    assert p.wait(timeout=900) == 0, p.stderr.read()
    rng = np.random.default_rng(14)
    out = tmp_path / "out"
    for delay in rng.uniform(8.0, 40.0, 2):
        p = _train(out)
        time.sleep(delay)
        kids = descendants(p.pid)
        p.send_signal(signal.SIGKILL)
        p.wait()
        assert not wait_gone(kids, timeout=20), "a worker outlived the killed train"
    p = _train(out)
    _, errs = p.communicate(timeout=900)
    assert p.returncode == 0, errs
    assert _weights(out / "policy.zip") == _weights(ref / "policy.zip")
    a, b = (json.loads((d / "train.json").read_text()) for d in (ref, out))
    assert a["transitions"] == b["transitions"] and b["data_s"] > 0 and b["train_s"] > 0
