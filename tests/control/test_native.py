"""The C kernels (reactdsl.control.native) give what the numpy code gives, and the zero-copy
views (pin_views) read what pinocchio's and coal's accessors return."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from reactdsl.control import native
from reactdsl.control.barrier import BrakingBarrier
from reactdsl.control.collision import CollisionRows
from reactdsl.control.limits import AccelerationBounds
from reactdsl.control.pin_views import NORMAL, POINT1, POINT2, D, DistanceResults, JointPlacements
from reactdsl.graph.collision_pairs import collision_plan
from reactdsl.graph.modes import expand
from reactdsl.spec import load_task
from reactdsl.world.assemble import assemble

TASKS = Path(__file__).resolve().parents[2] / "tasks"

pytestmark = pytest.mark.skipif(native.library() is None, reason="no C kernels here")


@pytest.fixture(scope="module", params=["lever", "pr2", "delta"])
def scene(request):
    task = load_task(TASKS / f"{request.param}.yaml")
    world = assemble(task, TASKS)
    return task, world, collision_plan(world), expand(task)


def _states(world, rng: np.random.Generator, n: int):
    """Random configurations around the neutral one (some beyond the limits) and speeds."""
    for _ in range(n):
        q = world.neutral() + rng.normal(0.0, 0.6, world.nq)
        qd = rng.normal(0.0, 1.0, world.nq) * rng.integers(0, 2, world.nq)
        yield q, qd


def test_box_kernel_is_the_numpy_box(scene) -> None:
    _task, world, _plan, _graph = scene
    bounds = AccelerationBounds.from_coordinates(world.coordinates)
    rng = np.random.default_rng(0)
    for q, qd in _states(world, rng, 2000):
        q = q + rng.uniform(-3.0, 3.0, world.nq) * rng.integers(0, 2, world.nq)
        lb, ub = bounds.box(q, 3.0 * qd, 0.2)
        lb0, ub0 = bounds.box_numpy(q, 3.0 * qd, 0.2)
        assert np.array_equal(lb, lb0) and np.array_equal(ub, ub0)   # bit for bit


def test_collision_kernels_give_the_numpy_rows(scene) -> None:
    task, world, cplan, graph = scene
    margin, act = task.collision.margin, task.collision.activation_distance
    fast = CollisionRows(world, cplan, graph, margin, act)
    ref = CollisionRows(world, cplan, graph, margin, act, native_kernels=False)
    assert fast._kernels is not None and ref._kernels is None
    rng = np.random.default_rng(1)
    rows = 0
    for i, (q, qd) in enumerate(_states(world, rng, 150)):
        mode, t = i % len(graph.modes), 0.37 * i
        braking = None if i % 5 == 0 else 1.0
        a = fast.rows(q, qd, t, mode, braking=braking)
        b = ref.rows(q, qd, t, mode, braking=braking)
        assert fast.last_candidates == ref.last_candidates
        assert np.array_equal(fast.last_pairs, ref.last_pairs)
        np.testing.assert_allclose(fast.last_speed, ref.last_speed, rtol=1e-13, atol=1e-13)
        np.testing.assert_array_equal(a[0], b[0])                       # coal's distances
        for x, y in zip(a[1:], b[1:], strict=True):                     # sums: last bits
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12)
        rows += len(a[0])
    assert rows > 50


def test_barrier_kernels_give_the_numpy_rows() -> None:
    rng = np.random.default_rng(2)
    accel = rng.uniform(0.5, 5.0, 9)
    fast = BrakingBarrier(0.02, 0.2, 0.2, accel)
    ref = BrakingBarrier(0.02, 0.2, 0.2, accel)
    ref._native = False                                                 # numpy only
    for k in (1, 3, 40, 200):                                           # buffers grow
        d = rng.uniform(-0.05, 0.6, k)
        jd = rng.normal(0.0, 1.0, (k, 9)) * rng.integers(0, 2, (k, 9))
        dd = rng.normal(0.0, 1.0, k)
        drift = rng.normal(0.0, 1.0, k)
        idx, a = fast.select(d, jd, dd)
        idx0, a0 = ref.select(d, jd, dd)
        assert (idx is None) == (idx0 is None)
        if idx is not None:
            assert np.array_equal(idx, idx0)
        np.testing.assert_allclose(a, a0, rtol=1e-14)
        lb, ub = -accel * rng.uniform(0, 1, 9), accel * rng.uniform(0, 1, 9)
        np.testing.assert_allclose(fast.rhs(d, jd, dd, drift, np.abs(drift) + 0.1, lb, ub),
                                   ref.rhs(d, jd, dd, drift, np.abs(drift) + 0.1, lb, ub),
                                   rtol=1e-13, atol=1e-13)
        # a mode with equality rows: design from given capacities, ĉ capped by them
        cap = rng.uniform(0.0, 3.0, k)
        idx, a = fast.select(d, jd, dd, cap)
        idx0, a0 = ref.select(d, jd, dd, cap)
        assert (idx is None) == (idx0 is None)
        if idx is not None:
            assert np.array_equal(idx, idx0)
        np.testing.assert_allclose(a, a0, rtol=1e-14)
        a_all = np.maximum(0.5 * cap, 1e-3)
        np.testing.assert_allclose(fast.rhs(d, jd, dd, drift, a_all, lb, ub, True),
                                   ref.rhs(d, jd, dd, drift, a_all, lb, ub, True),
                                   rtol=1e-13, atol=1e-13)


def test_views_read_what_the_accessors_return(scene) -> None:
    task, world, cplan, graph = scene
    rows = CollisionRows(world, cplan, graph, task.collision.margin, 0.3)
    model, data, gm, gd = rows.model, rows.data, rows.geometry, rows.geometry_data
    placements, results = JointPlacements.of(model, data), DistanceResults.of(model, data, gm, gd)
    assert placements is not None and results is not None
    q = world.neutral() + np.random.default_rng(3).normal(0.0, 0.5, world.nq)
    pin.updateGeometryPlacements(model, data, gm, gd, q)
    for j in range(model.njoints):
        np.testing.assert_array_equal(placements.array[j], np.concatenate(
            (data.oMi[j].rotation.ravel(order="F"), data.oMi[j].translation)))
    pin.computeDistances(gm, gd)
    for i in range(len(gm.collisionPairs)):
        res = gd.distanceResults[i]
        row = results.array[i]
        assert row[D] == res.min_distance
        np.testing.assert_array_equal(row[NORMAL], res.normal)
        np.testing.assert_array_equal(row[POINT1], res.getNearestPoint1())
        np.testing.assert_array_equal(row[POINT2], res.getNearestPoint2())


@pytest.mark.parametrize("kernels", [True, False], ids=["kernels", "numpy"])
def test_new_data_objects_are_followed(scene, kernels: bool) -> None:
    """``geometry_data`` (or ``data``) replaced by a fresh one, as the data generator does to
    forget coal's GJK guesses: the rows are those of a fresh instance, not stale results."""
    task, world, cplan, graph = scene
    margin, act = task.collision.margin, task.collision.activation_distance
    used = CollisionRows(world, cplan, graph, margin, act, native_kernels=kernels)
    rng = np.random.default_rng(4)
    states = list(_states(world, rng, 40))
    for i, (q, qd) in enumerate(states[:20]):
        used.rows(q, qd, 0.1 * i, i % len(graph.modes), braking=1.0)
    used.geometry_data = pin.GeometryData(used.geometry)
    used.data = used.model.createData()
    assert (used._kernels is not None) == kernels
    fresh = CollisionRows(world, cplan, graph, margin, act, native_kernels=kernels)
    for i, (q, qd) in enumerate(states[20:]):
        a = used.rows(q, qd, 0.1 * i, i % len(graph.modes), braking=1.0)
        b = fresh.rows(q, qd, 0.1 * i, i % len(graph.modes), braking=1.0)
        assert np.array_equal(used.last_pairs, fresh.last_pairs)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
