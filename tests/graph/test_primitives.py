"""Constraint primitives evaluate to what their definitions say, checked with pinocchio."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from reactdsl.graph.extra.pointing import axis_vector


def _value(b, name: str, q, qd=None, t: float = 0.0) -> np.ndarray:
    c = b.lib.constraints[name]
    fn = ca.Function("v", [b.sw.q, b.sw.qd, b.sw.t], [c.expr])
    qd = np.zeros(b.world.nq) if qd is None else qd
    return np.asarray(fn(q, qd, t)).ravel()


def _frames(b, q) -> pin.Data:
    data = b.world.model.createData()
    pin.framesForwardKinematics(b.world.model, data, q)
    return data


def test_discrete_placement(built) -> None:
    b = built("lever")
    q = b.world.neutral()
    q[b.world.index("lever")] = 0.25
    np.testing.assert_allclose(_value(b, "lever@closed", q), [0.25 + 0.6])


def test_grasp_error_matches_pinocchio(built) -> None:
    b = built("pr2")
    rng = np.random.default_rng(3)
    for g in b.task.grasps:
        q = b.world.neutral() + rng.uniform(-0.5, 0.5, b.world.nq)
        d = _frames(b, q)
        rel = d.oMf[b.world.frame_id(g.gripper)].inverse() * d.oMf[b.world.frame_id(g.handle)]
        target = pin.SE3(pin.rpy.rpyToMatrix(*g.rotation_rpy()), np.asarray(g.xyz))
        err = target.inverse() * rel
        v = _value(b, g.label, q)
        np.testing.assert_allclose(v[:3], rel.translation - target.translation, atol=1e-12)
        # the rotation rows are the logarithm θ·axis, here against pinocchio's log3
        np.testing.assert_allclose(v[3:], pin.log3(err.rotation), atol=1e-9)


def test_grasp_is_zero_at_the_grasp_pose(built) -> None:
    """Put the free cube exactly at the left gripper's grasp pose: all six rows vanish."""
    b = built("dual")
    g = next(g for g in b.task.grasps if g.gripper.startswith("left"))
    q = b.world.neutral()
    d = _frames(b, q)
    target = pin.SE3(pin.rpy.rpyToMatrix(*g.rotation_rpy()), np.asarray(g.xyz))
    handle_world = d.oMf[b.world.frame_id(g.gripper)] * target
    cube_in_handle = d.oMf[b.world.frame_id(g.handle)].inverse() * d.oMf[b.world.frame_id("cube")]
    cube_world = handle_world * cube_in_handle
    # at neutral q the cube's coordinates are 0, so the chain starts at joint cube/x's frame
    base = d.oMi[b.world.model.getJointId("cube/x")]
    rel = base.inverse() * cube_world
    i = b.world.index("cube/x")
    rpy = pin.rpy.matrixToRpy(rel.rotation)
    q[i:i + 6] = [*rel.translation, rpy[2], rpy[1], rpy[0]]
    np.testing.assert_allclose(_value(b, g.label, q), np.zeros(6), atol=1e-9)


def test_surface_placement_at_rest_on_a_moving_carrier(built) -> None:
    """A box resting on its rotating carrier satisfies contact rows at any t, and the no-slip
    rows vanish only when the box turns with the carrier."""
    b = built("delta")
    obj = b.task.objects[0]
    pl_name, pl = next((n, p) for n, p in obj.placements.items() if p.kind == "surface")
    t = 2.0
    ps, rs = b.world.frames.pose_at(pl.surface, t)
    surface = pin.SE3(rs, ps)
    off = pin.SE3(pin.rpy.rpyToMatrix(*pl.offset.rotation_rpy()), np.asarray(pl.offset.xyz))
    x = (pl.region.x or [0, 0])
    y = (pl.region.y or [0, 0])
    rest = surface * pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.1),
                             np.array([np.mean(x), np.mean(y), 0.0])) * off
    q = b.world.neutral()
    i = b.world.index(f"{obj.name}/x")
    rpy = pin.rpy.matrixToRpy(rest.rotation)
    q[i:i + 6] = [*rest.translation, rpy[2], rpy[1], rpy[0]]
    tag = f"{obj.name}@{pl_name}"
    np.testing.assert_allclose(_value(b, f"{tag}/contact", q, t=t), np.zeros(3), atol=1e-12)
    if f"{tag}/region" in b.lib.constraints:
        assert (_value(b, f"{tag}/region", q, t=t) <= 1e-12).all()
    slip = _value(b, f"{tag}/no_slip", q, t=t)
    assert np.abs(slip).max() > 1e-3  # the carrier turns under a box that stands still


def test_pointing_axis_vectors() -> None:
    np.testing.assert_allclose(axis_vector("-y"), [0, -1, 0])
    np.testing.assert_allclose(axis_vector([0, 0, 2]), [0, 0, 1])


def test_pointing_constraint_matches_its_definition(built) -> None:
    import math

    b = built("pr2")
    spec = next(c for c in b.task.constraints if c.kind == "pointing")
    c = spec.pointing
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = b.world.neutral() + rng.uniform(-0.4, 0.4, b.world.nq)
        d = _frames(b, q)
        f = d.oMf[b.world.frame_id(c.frame)]
        r = d.oMf[b.world.frame_id(c.target)].translation - f.translation
        u = f.rotation @ axis_vector(c.axis)
        expect = math.cos(c.max_angle) * math.sqrt(r @ r + 1e-6) - u @ r
        np.testing.assert_allclose(_value(b, spec.name, q), [expect], atol=1e-12)
