"""The shipped task files are valid and declare what the paper's benchmarks need."""

from __future__ import annotations

from pathlib import Path

import pytest

from reactdsl.spec import load_task
from reactdsl.spec.summary import summarize

TASKS = Path(__file__).resolve().parents[2] / "tasks"


@pytest.mark.parametrize("name", ["lever", "dual", "delta", "pr2"])
def test_task_validates(name: str) -> None:
    load_task(TASKS / f"{name}.yaml")


def test_lever_is_small() -> None:
    s = summarize(load_task(TASKS / "lever.yaml"), TASKS)
    assert s.dof == 7


def test_pr2_has_the_papers_23_dof() -> None:
    s = summarize(load_task(TASKS / "pr2.yaml"), TASKS)
    assert s.dof == 23
    assert s.robots[0].base_dof == 3
    assert len(s.robots[0].joints) == 17


@pytest.mark.parametrize("name", ["dual", "delta", "pr2"])
def test_benchmarks_have_at_least_20_dof(name: str) -> None:
    assert summarize(load_task(TASKS / f"{name}.yaml"), TASKS).dof >= 20


def test_dual_cube_can_be_held_by_two_grippers() -> None:
    task = load_task(TASKS / "dual.yaml")
    cube = next(o for o in task.objects if o.name == "cube")
    assert cube.max_grasps >= 2
    assert len({g.gripper for g in task.grasps if g.object == "cube"}) == 2


def test_delta_closes_its_chains() -> None:
    task = load_task(TASKS / "delta.yaml")
    assert len(task.loops) >= 2
    assert any(f.motion and f.motion.angular for f in task.frames)
    assert any(f.motion and f.motion.linear for f in task.frames)
