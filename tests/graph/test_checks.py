"""Compile-time checks fail with clear messages."""

from __future__ import annotations

from pathlib import Path

import pytest

from reactdsl.graph.checks import CompileError, check_graph, check_loops, check_selectors
from reactdsl.graph.modes import expand
from reactdsl.graph.stack import build_library
from reactdsl.graph.symbols import SymbolicWorld
from reactdsl.spec import load_text
from reactdsl.world.assemble import assemble

TASKS = Path(__file__).resolve().parents[2] / "tasks"
UR5 = "{package: example-robot-data, path: robots/ur_description/urdf/ur5_robot.urdf}"
BASE = f"""
name: t
robots: [{{name: arm, urdf: {UR5}, grippers: [{{name: hand, frame: tool0}}]}}]
objects:
  - name: lever
    joint: {{type: revolute, xyz: [0.5, 0, 0.3], axis: [0, 1, 0], limits: [-1, 1]}}
    handles: [{{name: grip, xyz: [0, 0, 0.2]}}]
    placements: {{closed: {{q: [-0.5]}}, open: {{q: [0.5]}}}}
"""


def _build(extra: str):
    task = load_text(BASE + extra, "t.yaml", TASKS)
    world = assemble(task, TASKS)
    graph = expand(task)
    sw = SymbolicWorld(world)
    return sw, graph, build_library(sw, graph)


def test_goal_unreachable_without_a_grasp() -> None:
    _, graph, _ = _build("start: {mode: {lever: closed}}\ngoal: {mode: {lever: open}}\n")
    with pytest.raises(CompileError, match="no goal mode is reachable from the start mode "
                                           r"\(lever=closed\)"):
        check_graph(graph)


def test_when_selecting_no_mode() -> None:
    sw, graph, _ = _build("""
grasps: [{gripper: arm/hand, handle: lever/grip}]
constraints:
  - {name: up, joint_range: {joint: lever, min: 0}, when: {holding: [lever], mode: {lever: open}}}
start: {mode: {lever: closed}}
goal: {mode: {lever: open}}
""")
    check_graph(graph)
    with pytest.raises(CompileError, match=r"constraints\[0\]\.when: constraint 'up' selects "
                                           "no mode"):
        check_selectors(sw, graph)


def test_loop_that_cannot_close() -> None:
    sw, graph, lib = _build("""
frames: [{name: far, xyz: [5, 0, 0]}]
grasps: [{gripper: arm/hand, handle: lever/grip}]
loops: [{name: reach, a: arm/tool0, b: far}]
start: {mode: {lever: closed}}
goal: {mode: {lever: open}}
""")
    with pytest.raises(CompileError, match="closure 'reach' cannot be closed near the start"):
        check_loops(sw, lib)


def test_delta_loops_close_at_the_start() -> None:
    from reactdsl.spec import load_task

    task = load_task(TASKS / "delta.yaml")
    world = assemble(task, TASKS)
    sw = SymbolicWorld(world)
    q = check_loops(sw, build_library(sw, expand(task)))
    assert q.shape == (world.nq,)
