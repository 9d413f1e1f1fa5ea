"""Collision rows (reactdsl.control.collision): distances, J_d, drift, modes, moving obstacles."""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest

from reactdsl.control.collision import CollisionRows
from reactdsl.control.shapes import BOX_ROUNDING
from reactdsl.graph.collision_pairs import collision_plan
from reactdsl.graph.modes import expand
from reactdsl.spec import load_task, load_text
from reactdsl.world.assemble import assemble
from reactdsl.world.transforms import se3

TASKS = Path(__file__).resolve().parents[2] / "tasks"


def _build(text: str | None = None, name: str = "lever"):
    task = load_task(TASKS / f"{name}.yaml") if text is None else load_text(text, "t.yaml",
                                                                            TASKS)
    world = assemble(task, TASKS)
    graph = expand(task)
    return world, collision_plan(world), graph


@pytest.fixture(scope="module")
def lever():
    return _build()


def _scene(objects: str, obstacles: str, frames: str = "frames: []") -> str:
    return f"""
name: scene
robots:   # far away: its rows never come within the activation distances used here
  - name: arm
    urdf: {{package: example-robot-data, path: robots/ur_description/urdf/ur5_robot.urdf}}
    base: {{xyz: [20, 20, 0]}}
{frames}
objects:
{objects}
obstacles:
{obstacles}
collision: {{margin: 0.01}}
start: {{mode: {{}}}}
goal: {{mode: {{}}}}
"""


FREE_SPHERE = """
  - name: ball
    joint: {type: free, parent: world, xyz: [0, 0, 0.3]}
    geometry: [{sphere: 0.005, xyz: [0.3, 0, 0]}]
    placements: {rest: {pose: {xyz: [0, 0, 0]}}}
"""


def _pick(rows, out, pair):
    """The row of one geometry pair from ``rows.rows`` output (it must be there)."""
    k = rows.row_names().index(pair)
    return tuple(x[k] for x in out)


def _ball_scene(obstacles: str, frames: str = "frames: []") -> str:
    return _scene(FREE_SPHERE, obstacles, frames).replace(
        "start: {mode: {}}", "start: {mode: {ball: rest}}").replace(
        "goal: {mode: {}}", "goal: {mode: {ball: rest}}")


# (1) distances agree with an independent coal query -----------------------------------------
def test_two_boxes_match_coal():
    text = _scene("""
  - name: block
    joint: {type: prismatic, parent: world, xyz: [0, 0, 0], axis: [1, 0, 0], limits: [-1, 1]}
    geometry: [{box: [0.2, 0.1, 0.1], rpy: [0, 0, 0.3]}]
    placements: {rest: {q: [0]}}
""", """
  - name: crate
    geometry: [{box: [0.1, 0.3, 0.2], xyz: [0.4, 0.05, 0.02], rpy: [0.2, 0.1, 0]}]
""").replace("start: {mode: {}}", "start: {mode: {block: rest}}").replace(
        "goal: {mode: {}}", "goal: {mode: {block: rest}}")
    world, cplan, graph = _build(text)
    rows = CollisionRows(world, cplan, graph, 0.01, 5.0, link_shapes="hull")
    rounded = CollisionRows(world, cplan, graph, 0.01, 5.0)   # the controller's model
    for x in (-0.5, 0.0, 0.15, 0.3):          # apart, and penetrating at 0.3
        q = np.concatenate((world.neutral()[:-1], [x]))
        assert world.coordinates[-1].name == "block"
        d, jd, dd, _ = _pick(rows, rows.rows(q, np.zeros(world.nq), 0.0, graph.start),
                             ("block/geom0", "crate/geom0"))
        ta = pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.3), np.array([x, 0, 0]))
        tb = pin.SE3(pin.rpy.rpyToMatrix(0.2, 0.1, 0), np.array([0.4, 0.05, 0.02]))
        res = coal.DistanceResult()
        ref = coal.distance(coal.Box(0.2, 0.1, 0.1), coal.Transform3s(ta.rotation, ta.translation),
                            coal.Box(0.1, 0.3, 0.2), coal.Transform3s(tb.rotation, tb.translation),
                            coal.DistanceRequest(), res)
        assert d == pytest.approx(ref, abs=1e-9)
        assert dd == pytest.approx(0.0, abs=1e-12)
        # boxes of the controller's model are rounded by BOX_ROUNDING: conservative by it
        d_r = _pick(rounded, rounded.rows(q, np.zeros(world.nq), 0.0, graph.start),
                    ("block/geom0", "crate/geom0"))[0]
        if ref > 0:
            assert d_r == pytest.approx(ref - 2 * BOX_ROUNDING, abs=1e-9)
        else:
            assert d_r < ref
        # the block slides along x: J_d = n_x on its coordinate, 0 elsewhere
        n = -np.asarray(res.normal)
        assert jd[-1] == pytest.approx(n[0], abs=1e-6)
        assert np.allclose(jd[:-1], 0.0)
    assert d < 0


# (2) J_d against finite differences on the lever world ---------------------------------------
def test_jacobian_matches_finite_differences(lever):
    world, cplan, graph = lever
    rows = CollisionRows(world, cplan, graph, 0.02, 0.5)
    rng = np.random.default_rng(1)
    h = 1e-6
    seen = set()
    for _ in range(25):
        q = world.neutral() + rng.normal(size=world.nq) * 0.4
        qd = rng.normal(size=world.nq)
        d, jd, dd, _ = rows.rows(q, qd, 0.0, graph.start)
        names = rows.row_names()
        dp, *_ = rows.rows(q + h * qd, qd, 0.0, graph.start)
        if rows.row_names() != names:
            continue
        dm, *_ = rows.rows(q - h * qd, qd, 0.0, graph.start)
        if rows.row_names() != names:
            continue
        fd = (dp - dm) / (2 * h)
        dp4, *_ = rows.rows(q + 4 * h * qd, qd, 0.0, graph.start)
        dm4, *_ = rows.rows(q - 4 * h * qd, qd, 0.0, graph.start)
        if rows.row_names() != names:
            continue
        fd4 = (dp4 - dm4) / (8 * h)
        for k, (a, b) in enumerate(names):
            assert dd[k] == pytest.approx(jd[k] @ qd, abs=1e-12)
            if abs(fd4[k] - fd[k]) > 1e-6 * (1 + abs(fd[k])):
                continue                          # closest features switch inside the step
            assert abs(fd[k] - dd[k]) < 1e-5 * (1 + abs(fd[k])), (a, b, fd[k], dd[k])
            other = {a, b} - {n for n in (a, b) if n.startswith("arm/")}
            if len(other) == 1 and len({a, b} & other) == 1:
                seen.add(other.pop().split("/")[0])
    assert {"wall", "lever"} <= seen


# (3) drift against the second finite difference (small sphere over a box face) ---------------
def test_drift_matches_second_difference():
    world, cplan, graph = _build(_ball_scene("""
  - name: floor
    geometry: [{box: [2, 2, 0.1], xyz: [0, 0, -0.05]}]
"""))
    r = 0.005
    rows = CollisionRows(world, cplan, graph, 0.01, 5.0)
    rng = np.random.default_rng(2)
    base = world.neutral()
    i0 = world.index("ball/x")
    pair = ("ball/geom0", "floor/geom0")
    largest = 0.0
    h = 1e-4
    for _ in range(10):
        q, qd = base.copy(), np.zeros(world.nq)
        q[i0:i0 + 6] = np.concatenate((rng.normal(size=3) * 0.05, rng.normal(size=3) * 0.3))
        qd[i0:i0 + 6] = rng.normal(size=6)
        d0, _, _, drift = _pick(rows, rows.rows(q, qd, 0.0, graph.start), pair)
        dp = _pick(rows, rows.rows(q + h * qd, qd, 0.0, graph.start), pair)[0]
        dm = _pick(rows, rows.rows(q - h * qd, qd, 0.0, graph.start), pair)[0]
        fdd = (dp - 2 * d0 + dm) / h**2
        # neglected: the witness point rolling on the sphere, at most r |ω|²
        bound = r * np.sum(np.abs(qd[i0 + 3:i0 + 6])) ** 2 + 1e-3
        assert abs(fdd - drift) < bound, (fdd, drift, bound)
        largest = max(largest, abs(fdd) / bound)
    assert largest > 5                             # the check is not trivial


# (4) pairs in contact in a mode are excluded ---------------------------------------------------
def test_held_object_not_checked_against_gripper(lever):
    world, cplan, graph = lever
    rows = CollisionRows(world, cplan, graph, 0.02, 0.5)
    held = next(m for m in graph.modes if m.held())
    placed = graph.modes[graph.start]
    gripper_joint = world.model.frames[world.frame_id("arm/hand")].parentJoint
    on_gripper = {g.name for g in world.geometry.geometryObjects
                  if g.parentJoint == gripper_joint}
    assert on_gripper

    def with_lever(mode):
        return {a if b == "lever/geom0" else b for a, b in rows.mode_pairs(mode)
                if "lever/geom0" in (a, b)}
    # a free gripper may touch what it can grasp (approach and retreat end in contact); the
    # rest of the arm is still kept clear of the placed lever
    assert not on_gripper & with_lever(placed)
    assert "arm/forearm_link_0" in with_lever(placed)
    assert not on_gripper & with_lever(held)
    # nor in the rows, even with every pair active
    wide = CollisionRows(world, cplan, graph, 0.02, 100.0)
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = world.neutral() + rng.normal(size=world.nq) * 0.3
        wide.rows(q, np.zeros(world.nq), 0.0, held)
        names = wide.row_names()
        assert len(names) == len(wide.mode_pairs(held))
        assert not any("lever/geom0" in pair and set(pair) & on_gripper for pair in names)
        wide.rows(q, np.zeros(world.nq), 0.0, placed)
        assert any("lever/geom0" in pair for pair in wide.row_names())


# (5) the activation distance filters ------------------------------------------------------------
def test_activation_distance_filters(lever):
    world, cplan, graph = lever
    q = world.neutral() + 0.2
    qd = np.zeros(world.nq)
    wide = CollisionRows(world, cplan, graph, 0.02, 100.0)
    dw, *_ = wide.rows(q, qd, 0.0, graph.start)
    assert len(dw) == len(wide.mode_pairs(graph.start))   # nothing skipped at 100 m
    gd = pin.GeometryData(wide.geometry)
    pin.computeDistances(world.model, world.model.createData(), wide.geometry, gd, q)
    for (a, b), dist in zip(wide.row_names(), dw, strict=True):  # no broad phase here
        k = wide.geometry.findCollisionPair(pin.CollisionPair(wide.names.index(a),
                                                              wide.names.index(b)))
        assert gd.distanceResults[k].min_distance == pytest.approx(dist, abs=1e-9)
    ref = dict(zip(wide.row_names(), dw, strict=True))
    for act in (0.05, 0.1, 0.3):
        rows = CollisionRows(world, cplan, graph, 0.02, act)
        d, jd, dd, drift = rows.rows(q, qd, 0.0, graph.start)
        assert (d < act).all()
        assert sorted(rows.row_names()) == sorted(k for k, v in ref.items() if v < act)
        assert jd.shape == (len(d), world.nq) and dd.shape == drift.shape == d.shape
    with pytest.raises(ValueError):
        CollisionRows(world, cplan, graph, 0.1, 0.05)


# (6) a moving obstacle: ḋ = −n·v_obstacle at q̇ = 0 ---------------------------------------------
def test_moving_obstacle_velocity():
    v = np.array([0.1, -0.2, 0.05])
    frames = ("frames:\n  - {name: belt, parent: world, xyz: [0.5, 0, 0.3], "
              f"motion: {{linear: {{velocity: [{v[0]}, {v[1]}, {v[2]}]}}}}}}")
    world, cplan, graph = _build(_ball_scene("""
  - name: pusher
    parent: belt
    geometry: [{box: [0.1, 0.1, 0.1], xyz: [0.1, 0, 0]}]
""", frames))
    assert world.moving_obstacles
    rows = CollisionRows(world, cplan, graph, 0.01, 5.0)
    q, qd = world.neutral(), np.zeros(world.nq)
    pair = ("ball/geom0", "pusher/geom0")
    h = 1e-5
    for t in (0.0, 0.1, 0.2):
        d, jd, dd, drift = _pick(rows, rows.rows(q, qd, t, graph.start), pair)
        k = rows.row_names().index(pair)
        n = -np.asarray(pin.computeDistance(rows.geometry, rows.geometry_data,
                                            int(rows.last_pairs[k])).normal)
        assert abs(dd) > 1e-3
        assert dd == pytest.approx(-n @ v, abs=1e-9)
        assert drift == pytest.approx(0.0, abs=1e-9)          # uniform motion
        dp = _pick(rows, rows.rows(q, qd, t + h, graph.start), pair)[0]
        dm = _pick(rows, rows.rows(q, qd, t - h, graph.start), pair)[0]
        assert (dp - dm) / (2 * h) == pytest.approx(dd, abs=1e-6)
        # the box (x faces at 0.55 + v_x t, 0.65 + v_x t) is where the frame is at t; the
        # ball's centre is at (0.3, 0, 0.3), on the box's centre line while |Δy|, |Δz| < 0.05
        assert d == pytest.approx(0.55 + v[0] * t - 0.3 - 0.005 - BOX_ROUNDING, abs=1e-6)


# (7) link shapes: fitted capsules contain the hulls; hulls on request ------------------------
def test_link_capsules_contain_hulls(lever):
    from reactdsl.control.capsule_fit import capsule_distance_bound, hull_points

    world, cplan, graph = lever
    caps = CollisionRows(world, cplan, graph, 0.02, 0.5)
    hulls = CollisionRows(world, cplan, graph, 0.02, 0.5, link_shapes="hull")
    assert caps.link_shapes == "capsule"
    meshes = 0
    for go, gc, gh in zip(world.geometry.geometryObjects, caps.geometry.geometryObjects,
                          hulls.geometry.geometryObjects, strict=True):
        if not isinstance(go.geometry, coal.BVHModelBase):
            assert type(gc.geometry) is type(go.geometry)
            continue
        meshes += 1
        assert isinstance(gc.geometry, coal.Capsule)
        assert isinstance(gh.geometry, coal.ConvexBase)
        local = go.placement.inverse() * gc.placement       # capsule frame in the mesh frame
        pts = hull_points(go.geometry)
        assert capsule_distance_bound(pts, local, gc.geometry.radius,
                                      2 * gc.geometry.halfLength) <= 1e-9
    assert meshes > 0
    with pytest.raises(ValueError):
        CollisionRows(world, cplan, graph, 0.02, 0.5, link_shapes="sphere")


def test_each_mode_checks_its_own_pairs_in_a_world_of_two_robots():
    """Dual joins two arm URDFs (pinocchio's appendModel, which leaves a collision pair for
    every pair of geometries across the two models): the pairs a mode checks must be the
    geometries of its body pairs, each once (until session 14 one pair id named up to 69
    pairs, and the arms were never checked against each other)."""
    world, plan, graph = _build(name="dual")
    assert len(world.geometry.collisionPairs), "the case under test: pairs already there"
    rows = CollisionRows(world, plan, graph, 0.01, 0.05)
    by_body: dict[str, list[str]] = {}
    for g, body in world.geometry_owner.items():
        by_body.setdefault(body, []).append(g)
    for mode in graph.modes:
        body_pairs = plan.pairs(world, mode) + plan.touch(world, mode)
        want = sorted(tuple(sorted((ga, gb))) for a, b in body_pairs
                      for ga in by_body.get(a, []) for gb in by_body.get(b, []))
        got = sorted(tuple(sorted(p)) for p in rows.mode_pairs(mode))
        assert got == want, mode
    arms = {tuple(sorted(p)) for p in rows.mode_pairs(graph.modes[0])}
    assert ("left/panda_hand_0", "right/panda_hand_0") in arms


@pytest.mark.parametrize("kernels", [True, False])
def test_a_held_part_may_touch_its_support_but_not_pass_through_it(kernels):
    """A held object and the supports of its placements are touch pairs: checked with the
    contact allowance (d = model distance + margin + r_a + r_b + CONTACT_ALLOWANCE), so
    ``d ≥ margin`` exactly when the true shapes overlap by at most the allowance. Until
    revision 5 they were not checked at all while the object was held, and dual's cube
    went 23–43 mm into the right table on its way."""
    from reactdsl.control.collision import CONTACT_ALLOWANCE
    world, plan, graph = _build(name="dual")
    held = next(m for m in graph.modes if m.label == "cube=right_side")
    assert ("cube", "right_table") in plan.touch(world, held)
    assert ("cube", "right_table") not in plan.pairs(world, held)
    margin = 0.01
    rows = CollisionRows(world, plan, graph, margin, 0.05, native_kernels=kernels)
    q = world.neutral()
    i = world.index("cube/x")
    cube = next(o for o in world.task.objects if o.name == "cube")
    for depth in (0.0, 0.005, 0.02):    # true overlap of the cube's bottom with the table
        # the table's top is at z = 0.15 around (0.45, 0.40); the cube is 7 cm
        at = pin.SE3(np.eye(3), np.array([0.45, 0.40, 0.15 + 0.035 - depth]))
        local = se3(cube.joint).inverse() * at
        q[i:i + 6] = [*local.translation, *pin.rpy.matrixToRpy(local.rotation)[::-1]]
        d = rows.rows(q, np.zeros_like(q), 0.0, held)[0]
        k = [n for n, (a, b) in enumerate(rows.row_names())
             if {a, b} == {"cube/geom0", "right_table/geom0"}]
        assert len(k) == 1, rows.row_names()
        assert d[k[0]] == pytest.approx(margin + CONTACT_ALLOWANCE - depth, abs=1e-6)
        assert (d[k[0]] >= margin) == (depth <= CONTACT_ALLOWANCE)
    # without touching (the measures' true-shape checkers) the pair is not there
    bare = CollisionRows(world, plan, graph, margin, 0.05, touching=False)
    bare.rows(q, np.zeros_like(q), 0.0, held)
    assert all({a, b} != {"cube/geom0", "right_table/geom0"} for a, b in bare.row_names())
