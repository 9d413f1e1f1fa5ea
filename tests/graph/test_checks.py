"""Compile-time checks fail with clear messages."""

from __future__ import annotations

from pathlib import Path

import pytest

from reactdsl.graph.checks import CompileError, check_graph, check_loops, check_selectors
from reactdsl.graph.modes import expand
from reactdsl.graph.stack import build_constraints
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
    return sw, graph, build_constraints(sw, graph)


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
    q = check_loops(sw, build_constraints(sw, expand(task)))
    assert q.shape == (world.nq,)


FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "good"


def _closures(path: Path):
    from reactdsl.spec import load_task

    task = load_task(path)
    sw = SymbolicWorld(assemble(task, path.parent))
    return task, sw, build_constraints(sw, expand(task))


def test_frame_loop_closes_at_the_start() -> None:
    """A frame loop's not_flipped inequality is not a residual (it reads −1 when closed)."""
    import casadi as ca
    import numpy as np

    task, sw, lib = _closures(FIXTURES / "frame_loop.yaml")
    q = check_loops(sw, lib)
    pose = ca.Function("p", [sw.q], [*sw.pose("left/hand"), *sw.pose("right_face")])
    pa, ra, pb, rb = (np.asarray(x) for x in pose(q))
    np.testing.assert_allclose(pa, pb, atol=1e-6)
    np.testing.assert_allclose(ra, rb, atol=1e-6)
    assert not np.allclose(q, 0)
    flipped = np.asarray(ca.Function("f", [sw.q], [lib.constraints["bolted/not_flipped"].expr])(q))
    assert float(flipped.ravel()[0]) == pytest.approx(-1.0, abs=1e-6)


def test_frame_loop_to_a_fixed_frame_compiles_like_a_point_loop() -> None:
    """The issue's case: the same file with ``type: frame`` and ``type: point``."""
    for kind in ("point", "frame"):
        sw, graph, lib = _build(f"""
frames: [{{name: dock, xyz: [0.6, 0.1, 0.4], rpy: [3.14159265, 0, 0]}}]
grasps: [{{gripper: arm/hand, handle: lever/grip}}]
loops: [{{name: docked, a: arm/tool0, b: dock, type: {kind}}}]
start: {{mode: {{lever: closed}}}}
goal: {{mode: {{lever: open}}}}
""")
        check_loops(sw, lib)


def test_a_frame_loop_that_closes_only_flipped_is_reported() -> None:
    task, sw, lib = _closures(FIXTURES / "loops.yaml")
    with pytest.raises(CompileError, match="closure 'loop1' closes only with the frames turned "
                                           "by more than 90°") as info:
        check_loops(sw, lib)
    assert info.value.path == ("loops", 1)
    assert str(info.value.locate(task)).startswith(f"{FIXTURES / 'loops.yaml'}:30:5: loops[1]: ")


def test_compile_errors_carry_the_position_of_their_construct(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from reactdsl.cli import app

    g = tmp_path / "g.yaml"
    g.write_text(BASE + "start: {mode: {lever: closed}}\ngoal: {mode: {lever: open}}\n")
    res = CliRunner().invoke(app, ["compile", str(g), "-o", str(tmp_path / "out")])
    assert res.exit_code == 2
    assert "Traceback" not in res.output
    assert res.output.strip().splitlines()[-1] == (
        f"{g}:10:7: goal: no goal mode is reachable from the start mode (lever=closed) "
        "through pick, place and handover transitions; add grasps or placements that "
        "connect them")
    assert not (tmp_path / "out").exists()


def test_graph_warns_with_the_position(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from reactdsl.cli import app

    g = tmp_path / "g.yaml"
    g.write_text(BASE + "start: {mode: {lever: closed}}\ngoal: {mode: {lever: open}}\n")
    res = CliRunner().invoke(app, ["graph", str(g), "-o", str(tmp_path / "g.dot")])
    assert res.exit_code == 0, res.output
    assert f"{g}:10:7: warning: goal: no goal mode is reachable" in res.output
