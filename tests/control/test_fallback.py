"""The braking tiers after a failed QP: equality rows are the last thing given up."""

from __future__ import annotations

import numpy as np

from reactdsl.control.blocks import Rows
from reactdsl.control.fallback import Fallback
from reactdsl.control.qp.select import make_solver

ACCEL = np.array([4.0, 4.0])


def _fallback() -> Fallback:
    return Fallback(2, 1e-3, 1e-2, 0.2, ACCEL, make_solver("auto"))


def test_feasible_box_and_equalities_brake_with_soft_rows() -> None:
    fb = _fallback()
    # x0 = 1 (a grasp row), box [−1, 1]², soft row x1 ≤ −2 outside the box: slack takes it
    res = fb.brake(np.zeros(2), -np.ones(2), np.ones(2),
                   {"equality": Rows(np.array([[1.0, 0.0]]), np.array([1.0])),
                    "collision": Rows(np.array([[0.0, 1.0]]), np.array([-2.0]))})
    assert res.status == "braked"
    np.testing.assert_allclose(res.qdd, [1.0, -1.0], atol=1e-6)


def test_an_equality_row_gives_way_to_the_box_by_as_little_as_possible() -> None:
    fb = _fallback()
    # the equality asks x0 = 2, the limit barrier allows x0 ≤ 1: the limit holds, and x0
    # gets as close to the grasp's request as it allows
    res = fb.brake(np.zeros(2), -np.ones(2), np.ones(2),
                   {"equality": Rows(np.array([[1.0, 0.0]]), np.array([2.0]))})
    assert res.status == "relaxed"
    np.testing.assert_allclose(res.qdd[0], 1.0, atol=1e-6)


def test_in_the_relaxed_tier_collision_rows_come_before_the_equalities() -> None:
    fb = _fallback()
    # equality x0 = 2 (out of the box), collision row x1 − x0 ≤ −0.5 ... (d̈ request):
    # with x0 at its bound 1 the row needs x1 ≤ 0.5; the equality also asks x1 = 1
    res = fb.brake(np.zeros(2), -np.ones(2), np.ones(2),
                   {"equality": Rows(np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([2.0, 1.0])),
                    "collision": Rows(np.array([[-1.0, 1.0]]), np.array([-0.5]))})
    assert res.status == "relaxed"
    assert res.qdd[1] - res.qdd[0] <= -0.5 + 0.01      # slack 0.5 W_eq / (W + W_eq)
