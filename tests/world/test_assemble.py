"""World assembly: one pinocchio model whose q is the task's flat configuration."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from reactdsl.spec import load_task, load_text
from reactdsl.world.assemble import assemble

ROOT = Path(__file__).resolve().parents[2]
TASKS = ROOT / "tasks"

UR5 = "{package: example-robot-data, path: robots/ur_description/urdf/ur5_robot.urdf}"
PR2 = "{package: example-robot-data, path: robots/pr2_description/urdf/pr2.urdf}"


def _task(body: str):
    return load_text(body, "inline.yaml", TASKS)


def _frame(world, name: str, q: np.ndarray) -> pin.SE3:
    data = world.model.createData()
    pin.framesForwardKinematics(world.model, data, q)
    return data.oMf[world.frame_id(name)]


def test_lever_world() -> None:
    w = assemble(load_task(TASKS / "lever.yaml"), TASKS)
    assert w.nq == w.model.nq == 7
    names = [c.name for c in w.coordinates]
    assert names[0] == "arm/shoulder_pan_joint" and names[-1] == "lever"
    c = w.coordinates[0]
    assert (c.velocity, c.acceleration) == (1.5, 4.0)  # task overrides URDF
    assert w.coordinates[-1].lower == -1.2 and w.coordinates[-1].owner == "object"
    owners = set(w.geometry_owner.values())
    assert {"lever", "wall", "arm/forearm_link"} <= owners
    q = w.neutral()
    np.testing.assert_allclose(_frame(w, "arm/hand", q).homogeneous,
                               _frame(w, "arm/tool0", q).homogeneous)
    # the handle turns about the lever's pivot (0.45, 0.15, 0.1) around world y
    for angle in (-0.6, 0.0, 0.9):
        q[-1] = angle
        p = _frame(w, "lever/grip", q).translation
        expect = np.array([0.45 + 0.28 * math.sin(angle), 0.15, 0.1 + 0.28 * math.cos(angle)])
        np.testing.assert_allclose(p, expect, atol=1e-12)


def test_free_object_coordinates_are_xyz_rpy() -> None:
    task = _task(f"""
name: free
robots: [{{name: arm, urdf: {UR5}}}]
frames: [{{name: table, xyz: [0.5, 0, 0.4], rpy: [0, 0, 0.3]}}]
objects:
  - name: cube
    joint: {{type: free, parent: table}}
    geometry: [{{box: [0.05, 0.05, 0.05]}}]
    placements: {{top: {{surface: table}}}}
start: {{mode: {{cube: top}}}}
goal: {{mode: {{cube: top}}}}
""")
    w = assemble(task, TASKS)
    assert [c.name for c in w.coordinates[-6:]] == [
        "cube/x", "cube/y", "cube/z", "cube/yaw", "cube/pitch", "cube/roll"]
    rng = np.random.default_rng(0)
    table = pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.3), np.array([0.5, 0, 0.4]))
    for _ in range(5):
        q = rng.uniform(-1, 1, w.nq)
        x, y, z, yaw, pitch, roll = q[-6:]
        expect = table * pin.SE3(pin.rpy.rpyToMatrix(roll, pitch, yaw), np.array([x, y, z]))
        np.testing.assert_allclose(_frame(w, "cube", q).homogeneous, expect.homogeneous,
                                   atol=1e-12)


def _mobile_pr2(base: str, active: str):
    """A PR2 on a planar base (``base``: the flow mapping of ``base``) with ``active`` joints."""
    return _task(f"""
name: mobile
robots:
  - name: pr2
    urdf: {PR2}
    base: {base}
    joints: {{active: [{active}]}}
start: {{mode: {{}}}}
goal: {{mode: {{}}, region: [{{position: {{frame: pr2/base_link, lower: [0, null, null]}}}}]}}
""")


def test_planar_base_and_continuous_joints() -> None:
    task = _mobile_pr2("{joint: planar, xyz: [1, 2, 0], limits: {x: [-3, 3]}}",
                       "torso_lift_joint, r_forearm_roll_joint, r_wrist_roll_joint")
    w = assemble(task, TASKS)
    assert [c.name for c in w.coordinates[:3]] == ["pr2/base_x", "pr2/base_y", "pr2/base_yaw"]
    assert w.nq == w.model.nq == 6
    roll = w.coordinates[w.index("pr2/r_forearm_roll_joint")]
    assert roll.kind == "continuous" and roll.lower == -math.inf
    assert w.coordinates[0].lower == -3.0
    # no yaw range: the base turns freely, an angle that wraps like a continuous joint
    yaw = w.coordinates[2]
    assert (yaw.kind, yaw.lower, yaw.upper, yaw.wraps) == ("continuous", -math.inf, math.inf,
                                                            True)
    assert not w.coordinates[0].wraps
    q = np.zeros(w.nq)
    q[:3] = [0.5, -0.25, math.pi / 2]
    base = _frame(w, "pr2/base_footprint", q)
    np.testing.assert_allclose(base.translation, [1.5, 1.75, 0.0], atol=1e-12)
    np.testing.assert_allclose(base.rotation, pin.rpy.rpyToMatrix(0, 0, math.pi / 2), atol=1e-12)


def test_planar_base_with_a_yaw_range_is_bounded() -> None:
    task = _mobile_pr2("{joint: planar, limits: {yaw: [-1.0, 2.0]}}", "torso_lift_joint")
    yaw = assemble(task, TASKS).coordinates[2]
    assert (yaw.kind, yaw.lower, yaw.upper, yaw.wraps) == ("revolute", -1.0, 2.0, False)


@pytest.mark.parametrize("name", ["dual", "delta", "pr2"])
def test_benchmark_worlds(name: str) -> None:
    from reactdsl.spec.summary import summarize

    task = load_task(TASKS / f"{name}.yaml")
    w = assemble(task, TASKS)
    assert w.nq == w.model.nq == summarize(task, TASKS).dof
    assert len({c.name for c in w.coordinates}) == w.nq
    for g in task.grasps:
        w.frame_id(g.gripper)
        w.frame_id(g.handle)


@pytest.mark.parametrize("name", ["lever", "dual", "delta", "pr2"])
def test_symbolic_kinematics_of_task_worlds_match_pinocchio(name: str) -> None:
    """Every frame of every task's world (the delta URDF and objects included), to 1e-9."""
    from reactdsl.world.kinematics import SymbolicKinematics

    w = assemble(load_task(TASKS / f"{name}.yaml"), TASKS)
    kin = SymbolicKinematics(w.model)
    fk = kin.casadi_function()
    data = w.model.createData()
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = w.neutral() + rng.uniform(-1.0, 1.0, w.nq)
        pin.framesForwardKinematics(w.model, data, q)
        p, r = (np.asarray(x) for x in fk(q))
        for k, of in enumerate(data.oMf):
            np.testing.assert_allclose(p[:, k], of.translation, atol=1e-9)
            np.testing.assert_allclose(r[:, 3 * k:3 * k + 3], of.rotation, atol=1e-9)
