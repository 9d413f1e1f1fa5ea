"""task_hash: the task without its learning section and description, plus the URDF bytes."""

from __future__ import annotations

import shutil
from pathlib import Path
from types import SimpleNamespace

import pytest

from reactdsl.learn.common.task_hash import task_hash
from reactdsl.spec import load_task
from reactdsl.spec.urdf import resolve

ROOT = Path(__file__).resolve().parents[3]
LEVER = ROOT / "tasks" / "lever.yaml"


def hash_of(path: Path) -> str:
    return task_hash(SimpleNamespace(task=load_task(path), path=path))


@pytest.fixture()
def lever_copy(tmp_path: Path):
    """``write(text)``: a copy of the lever task with edited text, its URDF beside it."""
    spec = load_task(LEVER)
    urdf = resolve(spec.robots[0].urdf.package, spec.robots[0].urdf.path, LEVER.parent)
    shutil.copy(urdf, tmp_path / "ur5.urdf")
    base = LEVER.read_text().replace(
        "{package: example-robot-data, path: robots/ur_description/urdf/ur5_robot.urdf}",
        "{path: ur5.urdf}")
    count = [0]

    def write(edit=lambda s: s) -> Path:
        count[0] += 1
        path = tmp_path / f"lever{count[0]}.yaml"
        path.write_text(edit(base))
        return path
    return write


def test_stable_and_blind_to_learning_and_description(lever_copy):
    h = hash_of(LEVER)
    assert len(h) == 64 and h == hash_of(LEVER)
    local = hash_of(lever_copy())
    assert local != h  # the spec names its URDF differently
    assert hash_of(lever_copy()) == local
    assert hash_of(lever_copy(lambda s: s.replace(
        "description: A UR5", "description: Another UR5"))) == local
    assert hash_of(lever_copy(
        lambda s: s + "learning: {episodes: 5, epochs: 2, seed: 3}\n")) == local


def test_changes_with_the_task_and_the_urdf(lever_copy, tmp_path):
    h = hash_of(lever_copy())
    assert hash_of(lever_copy(lambda s: s.replace("margin: 0.02", "margin: 0.03"))) != h
    assert hash_of(lever_copy(lambda s: s.replace("open: {q: [0.6]}", "open: {q: [0.7]}"))) != h
    path = lever_copy()
    urdf = tmp_path / "ur5.urdf"
    urdf.write_text(urdf.read_text() + "\n<!-- edited -->\n")
    assert hash_of(path) != h
