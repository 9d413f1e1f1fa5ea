"""Forced paths: a sphere on the only path a 1-DOF object (and the hand holding it) must sweep
to the goal is refused by the obstacle protocol; one off that path is not."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from reactdsl.learn.disturb import DisturbSpec, Measure, probes_for
from reactdsl.learn.disturb.forced_path import controller_bodies, forced_paths, path_blocked, trace
from reactdsl.learn.disturb.obstacle import AppearingObstacle
from reactdsl.learn.episode import run_episode
from reactdsl.viz.replay_scene import collision_bodies

R = 0.05


@pytest.fixture
def held(env, grasp):
    """A valid state of the grasp mode (the hand holds the lever's grip)."""
    return env.sampler.sample(np.random.default_rng([0, 0]), grasp)


def _hand_at(lever, q: np.ndarray, qo: float) -> np.ndarray:
    """Where the hand's frame is when the lever turns to ``qo`` with the grasp kept rigid."""
    w = lever.world
    m, d = w.model, w.model.createData()
    j, f = m.getJointId("lever"), m.getFrameId("arm/hand")
    pin.forwardKinematics(m, d, q)
    rel = d.oMi[j].inverse() * pin.updateFramePlacement(m, d, f)
    q2 = q.copy()
    q2[w.index("lever")] = qo
    pin.forwardKinematics(m, d, q2)
    return (d.oMi[j] * rel).translation.copy()


def test_the_lever_has_one_bounded_forced_path_to_open(lever, env, start) -> None:
    env.reset(options={"state": start})
    (p,) = forced_paths(env)
    assert (p.obj, p.revolute, p.bounded, p.goals) == ("lever", True, True, [0.6])


def test_a_sphere_on_the_held_levers_arc_blocks_it_one_beyond_the_goal_does_not(
        lever, env, held) -> None:
    env.reset(options={"state": held})
    q = np.asarray(env.state.q, dtype=float)
    qo = float(q[lever.world.index("lever")])
    assert qo < 0.3  # the goal (0.6) is ahead
    bodies, sphere, m = controller_bodies(env), coal.Sphere(R), 0.02
    # on the arc the hand will sweep, 0.3 rad on: only the grasped hand's link reaches it
    # there before the lever does (the hand sits 5 cm above the grip)
    assert path_blocked(env, bodies, sphere, _hand_at(lever, q, qo + 0.3), m) == "lever"
    # the same arc, but beyond the goal: the lever stops at 0.6 rad before reaching it
    assert path_blocked(env, bodies, sphere, _hand_at(lever, q, 0.6 + 0.6), m) is None
    # 30 cm to the side of the arc's plane
    assert path_blocked(env, bodies, sphere,
                        _hand_at(lever, q, qo + 0.3) + [0.0, 0.3, 0.0], m) is None


def test_a_free_levers_own_sweep_counts_too(lever, env, start) -> None:
    env.reset(options={"state": start})  # lever=closed (q = -0.6), the hand elsewhere
    pivot = np.array([0.45, 0.15, 0.1])
    upright = pivot + [0.0, 0.0, 0.2]  # where the lever's box passes at q = 0
    bodies = controller_bodies(env)
    assert path_blocked(env, bodies, coal.Sphere(R), upright, 0.02) == "lever"
    assert path_blocked(env, bodies, coal.Sphere(R), upright + [0, 0.3, 0], 0.02) is None


def _grip_link_at(lever, q: np.ndarray, qo: float, out: float) -> np.ndarray:
    """``out`` m beyond the hand's frame, along the grip's axis, where the hand would be
    holding the grip with the lever at ``qo``: on the hand's own link (the UR5's wrist 3),
    clear of the lever's box."""
    from reactdsl.world.transforms import se3

    w = lever.world
    m, d = w.model, w.model.createData()
    q2 = q.copy()
    q2[w.index("lever")] = qo
    pin.forwardKinematics(m, d, q2)
    grip = pin.updateFramePlacement(m, d, m.getFrameId("lever/grip"))
    hand = grip * se3(lever.task.grasps[0]).inverse()
    return hand.translation + out * grip.rotation[:, 2]


def test_a_sphere_where_the_hand_must_hold_the_free_lever_blocks_it(
        lever, env, start, held, monkeypatch) -> None:
    import reactdsl.learn.disturb.forced_path as fp

    env.reset(options={"state": start})  # lever=closed, nothing holds it
    q = np.asarray(env.state.q, dtype=float)
    bodies, sphere, m = controller_bodies(env), coal.Sphere(R), 0.02
    on_path = _grip_link_at(lever, q, 0.0, 0.08)   # halfway to open
    assert path_blocked(env, bodies, sphere, on_path, m) == "lever"
    # beyond the goal the lever never goes, so neither does the hand that moves it
    assert path_blocked(env, bodies, sphere, _grip_link_at(lever, q, 1.2, 0.08), m) is None
    # the lever's own sweep does not reach there: it is the future grip that blocks
    (grip,) = fp._future_grips(env, forced_paths(env)[0], bodies)
    monkeypatch.setattr(fp, "_future_grips", lambda *a: [])
    assert path_blocked(env, bodies, sphere, on_path, m) is None
    # the link's pose it assumes is where the link is when the hand does hold the grip
    env.reset(options={"state": held})
    w = lever.world
    md, d = w.model, w.model.createData()
    pin.forwardKinematics(md, d, np.asarray(held.q, dtype=float))
    b, rel = grip[0]
    real = d.oMi[md.getJointId("lever")].inverse() * d.oMi[b.joint] * b.placement
    np.testing.assert_allclose(rel.homogeneous, real.homogeneous, atol=2e-3)


def test_clear_path_refuses_the_blocking_sphere_and_the_lever_still_opens(
        lever, env, held, script, open_) -> None:
    # the earlier rule ('ahead') puts the sphere on the arc ahead of the holding hand
    ahead = AppearingObstacle(np.random.default_rng(1), 1.0, R, "ahead")
    run_episode(env, script([open_]), start=held, probes=[ahead, Measure()])
    rep = ahead.report()
    assert rep["applied"] and rep["while_holding"] and rep["rejected_on_path"] == 0
    env.reset(options={"state": held})
    assert path_blocked(env, controller_bodies(env), coal.Sphere(R),
                        np.array(rep["centre"]), 0.02) == "lever"
    # the path rule refuses those candidates; the one it keeps leaves the arc open
    clear = AppearingObstacle(np.random.default_rng(1), 1.0, R, "clear_path")
    res = run_episode(env, script([open_]), start=held, probes=[clear, Measure()])
    rep = res.extra["obstacle"]
    assert rep["rejected_on_path"] >= 1 and rep["first_rejections"][0]["object"] == "lever"
    assert rep["applied"] and res.success
    assert res.extra["measure"]["penetration_steps"] == 0


def test_placement_is_a_setting_with_a_checked_value() -> None:
    ob = probes_for(DisturbSpec("obstacle", obstacle_placement="ahead"), 0, 0, 5.0)[0]
    assert ob.placement == "ahead"
    assert probes_for(DisturbSpec("obstacle"), 0, 0, 5.0)[0].placement == "clear_path"
    with pytest.raises(ValueError, match="obstacle placement 'nowhere'"):
        DisturbSpec("obstacle", obstacle_placement="nowhere")


def test_a_pinned_arm_is_traced_so_a_sphere_on_its_forearms_path_blocks(
        lever, env, held, start) -> None:
    # the UR5 (6 joints) holding the grip with a full 6-D grasp: q_o fixes every joint
    env.reset(options={"state": held})
    (p,) = forced_paths(env)
    qo = float(env.state.q[p.index])
    qs = trace(env, p, np.linspace(qo, 0.6, 30))
    assert qs is not None and len(qs) == 30
    f, *_ = env.compiled.mode_function(env.state.mode).call_views(
        qs[-1], np.zeros(lever.world.nq), np.array([0.0]))
    assert np.abs(np.asarray(f).ravel()[env.controller.rows.position[env.state.mode].equality]
                  ).max() < 1e-6  # still on the grasp rows at the goal
    m, d = lever.world.model, lever.world.model.createData()
    wrist = m.getJointId("arm/wrist_1_joint")
    pin.forwardKinematics(m, d, np.asarray(env.state.q, dtype=float))
    now = d.oMi[wrist].translation.copy()
    pin.forwardKinematics(m, d, qs[-1])
    later = d.oMi[wrist].translation.copy()
    assert np.linalg.norm(later - now) > 2 * R + 0.02  # far from where it is now
    assert path_blocked(env, controller_bodies(env), coal.Sphere(R), later,
                        0.02) == "lever"
    # in the free mode (lever=closed) nothing pins the arm: no trace
    env.reset(options={"state": start})
    assert trace(env, p, np.linspace(-0.6, 0.6, 5)) is None


def _nearest(bodies, poses, centre: np.ndarray) -> float:
    tf = coal.Transform3s(np.eye(3), centre)
    return min(coal.distance(coal.Sphere(R), tf, b.shape,
                             coal.Transform3s(p[:3, :3], p[:3, 3]), coal.DistanceRequest(),
                             coal.DistanceResult())
               for b, p in zip(bodies, poses, strict=True) if b.shape is not None)


def test_a_sphere_must_clear_the_controllers_capsules_not_only_the_meshes(
        lever, env, start) -> None:
    env.reset(options={"state": start})
    ob = AppearingObstacle(np.random.default_rng(0), 1.0, R)
    ob.start(env)
    w = lever.world
    m, d = w.model, w.model.createData()
    pin.forwardKinematics(m, d, np.asarray(env.state.q, dtype=float))
    a = d.oMi[m.getJointId("arm/shoulder_lift_joint")].translation
    b = d.oMi[m.getJointId("arm/elbow_joint")].translation
    axis = (b - a) / np.linalg.norm(b - a)
    side = np.array([0.0, 1.0, 0.0]) - axis * axis[1]
    side /= np.linalg.norm(side)
    need = lever.task.collision.margin + 0.01
    meshes, capsules = collision_bodies(w), controller_bodies(env)
    pm = ob._poser.poses(meshes, env.state.q, 0.0)
    pc = ob._poser.poses(capsules, env.state.q, 0.0)
    # beside the upper arm: clear of its mesh, inside the capsule the controllers use for it
    found = [c for c in (0.5 * (a + b) + s * side for s in np.arange(0.05, 0.3, 0.005))
             if _nearest(meshes, pm, c) >= need and _nearest(capsules, pc, c) < need]
    assert found
    assert not ob._clear(env, found[0], need)


def test_a_sphere_inside_a_moving_links_braking_distance_is_refused(lever, env, start) -> None:
    # the same spot beside the forearm is fine while the arm rests and refused while the
    # elbow swings the forearm towards it faster than the controllers can brake in the gap
    w = lever.world
    m, d = w.model, w.model.createData()
    q = np.asarray(start.q, dtype=float)
    pin.forwardKinematics(m, d, q)
    wj = m.getJointId("arm/wrist_1_joint")
    wrist = d.oMi[wj].translation.copy()
    q2 = q.copy()
    q2[w.index("arm/elbow_joint")] += 1e-4            # where the elbow moves the wrist
    pin.forwardKinematics(m, d, q2)
    tangent = d.oMi[wj].translation - wrist
    tangent /= np.linalg.norm(tangent)
    ob = AppearingObstacle(np.random.default_rng(0), 1.0, R)
    need = lever.task.collision.margin + 0.01
    spot, sign = None, 0.0
    for sgn in (1.0, -1.0):
        for gap in np.arange(0.06, 0.4, 0.01):       # the nearest spot ahead that is clear
            c = wrist + sgn * tangent * (R + need + gap)
            env.reset(options={"state": start})
            ob.start(env)
            if ob._clear(env, c, need):
                spot, sign = c, sgn
                break
        if spot is not None:
            break
    assert spot is not None
    qd = np.zeros_like(q)
    qd[w.index("arm/elbow_joint")] = 2.0 * sign       # rad/s: the forearm swings at ~0.8 m/s
    moving = start.copy()
    moving.qd = qd
    env.reset(options={"state": moving})
    ob.start(env)
    assert not ob._clear(env, spot, need)
    env.reset(options={"state": start})
    ob.start(env)
    assert ob._clear(env, spot, need)
