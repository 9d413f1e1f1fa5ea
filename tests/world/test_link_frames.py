"""Frames fixed on robot links (``frames[].parent: robot/link``) ride the link."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

from reactdsl.graph.modes import expand
from reactdsl.graph.stack import build_constraints
from reactdsl.graph.symbols import SymbolicWorld
from reactdsl.spec import load_task
from reactdsl.world.assemble import assemble
from reactdsl.world.transforms import se3

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "good"


def test_frames_on_links_move_with_the_joints() -> None:
    task = load_task(FIXTURES / "wrist_camera.yaml")
    world = assemble(task, FIXTURES)
    frames = {f.name: f for f in task.frames}
    data = world.model.createData()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = world.neutral() + rng.uniform(-1, 1, world.nq)
        pin.framesForwardKinematics(world.model, data, q)
        pose = {n: data.oMf[world.model.getFrameId(n)] for n in
                ("arm/wrist_3_link", "arm/hand", "cam", "cam_optical", "tip")}
        want_cam = pose["arm/wrist_3_link"] * se3(frames["cam"])
        np.testing.assert_allclose(pose["cam"].homogeneous, want_cam.homogeneous, atol=1e-12)
        np.testing.assert_allclose(pose["cam_optical"].homogeneous,
                                   (want_cam * se3(frames["cam_optical"])).homogeneous,
                                   atol=1e-12)
        np.testing.assert_allclose(pose["tip"].homogeneous,
                                   (pose["arm/hand"] * se3(frames["tip"])).homogeneous,
                                   atol=1e-12)
    # a frame on a link is not a world frame: it depends on q, and the symbolic pose agrees
    sw = SymbolicWorld(world)
    p, r = sw.pose("cam")
    fn = ca.Function("cam", [sw.q], [p, r])
    q = world.neutral() + 0.3
    pin.framesForwardKinematics(world.model, data, q)
    pv, rv = (np.asarray(x) for x in fn(q))
    np.testing.assert_allclose(pv.ravel(), data.oMf[world.model.getFrameId("cam")].translation,
                               atol=1e-9)
    assert ca.depends_on(p, sw.q)


def test_pointing_and_position_constraints_use_link_frames() -> None:
    task = load_task(FIXTURES / "wrist_camera.yaml")
    world = assemble(task, FIXTURES)
    sw = SymbolicWorld(world)
    graph = expand(task)
    lib = build_constraints(sw, graph)
    watch = [n for n in lib.constraints if n.startswith("watch_grip")]
    held = [m.index for m in graph.modes if m.held()]
    assert watch and held
    assert all(set(watch) <= set(lib.stacks[i]) for i in held)
    watch_expr = ca.vertcat(*[lib.constraints[n].expr for n in watch])
    # the pointing row depends on the wrist joint, which moves the camera
    wrist = world.index("arm/wrist_3_joint")
    assert ca.depends_on(watch_expr, sw.q[wrist])
    tip = ca.vertcat(*[c.expr for n, c in lib.constraints.items()
                       if n.startswith("tip_above_table")])
    assert ca.depends_on(tip, sw.q[wrist - 1])
