"""Acceleration box bounds from position, velocity and acceleration limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reactdsl.control.barrier import braking_barrier
from reactdsl.control.limits import LIMIT_BRAKING_FRACTION, AccelerationBounds
from reactdsl.world.coordinates import Coordinate


def _bounds() -> AccelerationBounds:
    return AccelerationBounds.from_coordinates([
        Coordinate("a", "robot", "r", "revolute", -1.0, 1.0, 2.0, 4.0),
        Coordinate("b", "robot", "r", "continuous", -math.inf, math.inf, 1.0, 3.0),
    ])


def test_inside_limits_at_rest_the_box_is_the_acceleration_limit() -> None:
    lb, ub = _bounds().box(np.zeros(2), np.zeros(2), tau=0.2)
    np.testing.assert_allclose(lb, [-4.0, -3.0])
    np.testing.assert_allclose(ub, [4.0, 3.0])


def test_near_a_position_limit_the_braking_barrier_bounds_q_ddot() -> None:
    q = np.array([0.95, 0.0])
    qd = np.array([0.3, 0.0])
    lb, ub = _bounds().box(q, qd, tau=0.2)
    a = LIMIT_BRAKING_FRACTION * 4.0
    assert ub[0] == pytest.approx(-float(braking_barrier(np.array(0.05), np.array(-0.3), a, 0.2)))
    assert -4.0 < ub[0] < 0.0   # decelerating, within the acceleration bound
    assert lb[0] == -4.0


def test_at_and_beyond_a_position_limit_the_box_is_critically_damped() -> None:
    for q0 in (1.0, 1.05):
        q, qd = np.array([q0, 0.0]), np.array([0.1, 0.0])
        ub = _bounds().box(q, qd, tau=0.2)[1]
        assert ub[0] == pytest.approx(-25.0 * (q0 - 1.0) - 10.0 * 0.1)


def test_fast_approach_to_a_limit_stops_before_it() -> None:
    b = _bounds()
    q, qd, dt = np.array([0.0, 0.0]), np.array([2.0, 0.0]), 0.005   # at the velocity bound
    for _ in range(400):
        lb, ub = b.box(q, qd, tau=0.2)
        qdd = ub                      # push towards the upper limit as hard as allowed
        qd = qd + qdd * dt
        q = q + qd * dt
        assert q[0] <= 1.0 + 1e-3


def test_velocity_limit_is_first_order() -> None:
    lb, ub = _bounds().box(np.zeros(2), np.array([0.0, 0.9]), tau=0.2)
    np.testing.assert_allclose(ub[1], (1.0 - 0.9) / 0.2)


def test_crossed_bounds_collapse_inside_the_acceleration_limit() -> None:
    q = np.array([1.5, 0.0])  # far beyond the upper limit, still moving up
    qd = np.array([1.9, 0.0])
    lb, ub = _bounds().box(q, qd, tau=0.2)
    assert lb[0] <= ub[0]
    assert -4.0 <= lb[0] <= 4.0


def test_coupled_box_designs_the_limit_barrier_for_the_coupled_capacity() -> None:
    b = _bounds()
    q, qd = np.array([0.7, 0.0]), np.array([0.8, 0.2])
    np.testing.assert_allclose(b.box_coupled(q, qd, 0.2, b.accel), b.box_numpy(q, qd, 0.2))
    # a coordinate that can only be braked at 1 rad/s² (through a grasp) must slow earlier
    lb, ub = b.box_coupled(q, qd, 0.2, np.array([1.0, 3.0]))
    want = -braking_barrier(np.array([0.3]), np.array([-0.8]), LIMIT_BRAKING_FRACTION * 1.0, 0.2)
    np.testing.assert_allclose(ub[0], max(want[0], -4.0))
    assert ub[0] < b.box_numpy(q, qd, 0.2)[1][0]


def test_coupled_box_kernel_gives_the_numpy_numbers() -> None:
    from reactdsl.control import native

    if native.library() is None:
        pytest.skip("no C kernels on this machine")
    b = _bounds()
    q, qd = np.array([0.7, 0.3]), np.array([0.8, -0.2])
    cap = np.array([1.0, 2.5])
    got = b.box(q, qd, 0.2, cap)
    np.testing.assert_allclose(got, b.box_coupled(q, qd, 0.2, cap), rtol=0, atol=1e-15)
    np.testing.assert_allclose(b.box(q, qd, 0.2), b.box_numpy(q, qd, 0.2), rtol=0, atol=1e-15)
    other = np.array([3.0, 2.5])                  # another capacity array: table rebuilt
    np.testing.assert_allclose(b.box(q, qd, 0.2, other), b.box_coupled(q, qd, 0.2, other),
                               rtol=0, atol=1e-15)
