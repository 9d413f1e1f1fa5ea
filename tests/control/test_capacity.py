"""Braking capacity over the constrained motion: a feasible lower bound of the LP."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from reactdsl.control.capacity import NullSpace


def _lp(j: np.ndarray, a_rows: np.ndarray, accel: np.ndarray) -> float:
    """max j·x s.t. A x = 0, |x| ≤ a (the exact capacity)."""
    res = linprog(-j, A_eq=a_rows, b_eq=np.zeros(len(a_rows)),
                  bounds=list(zip(-accel, accel, strict=True)), method="highs")
    assert res.success
    return -res.fun


def test_without_equalities_it_is_the_box_optimum() -> None:
    ns = NullSpace(np.array([1.0, 2.0, 4.0]))
    ns.update(np.zeros((0, 3)))
    assert not ns.coupled
    np.testing.assert_allclose(ns.capacity(np.array([[1.0, -0.5, 0.25]])), [1 + 1 + 1])
    np.testing.assert_allclose(ns.coordinate_capacity(), [1.0, 2.0, 4.0])


def test_a_held_coordinate_gets_what_its_holder_can_give() -> None:
    # x2 = 2 x0 (an object moved through a lever arm of 2 by joint 0): x2 can reach
    # 2 a0 = 2, not its own bound 10
    accel = np.array([1.0, 1.0, 10.0])
    ns = NullSpace(accel)
    ns.update(np.array([[2.0, 0.0, -1.0]]))
    cap = ns.coordinate_capacity()
    np.testing.assert_allclose(cap, [1.0, 1.0, 2.0], atol=1e-9)


@pytest.mark.parametrize("seed", range(20))
def test_random_lower_bounds_are_feasible_and_close(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, m = 8, int(rng.integers(1, 5))
    accel = rng.uniform(0.1, 5.0, n)
    a_rows = rng.normal(size=(m, n))
    rows = rng.normal(size=(4, n))
    ns = NullSpace(accel)
    ns.update(a_rows)
    got = ns.capacity(rows)
    exact = np.array([_lp(j, a_rows, accel) for j in rows])
    assert np.all(got <= exact + 1e-9)          # a lower bound: barriers stay conservative
    assert np.all(got >= 0.5 * exact)           # and not a useless one (median 0.88)


def test_a_row_the_equalities_fix_keeps_the_box_capacity() -> None:
    # a resting object: x1 = 0 by an equality; its limit barrier is left to that row
    accel = np.array([2.0, 3.0])
    ns = NullSpace(accel)
    ns.update(np.array([[0.0, 1.0]]))
    np.testing.assert_allclose(ns.coordinate_capacity(), [2.0, 3.0])


def test_the_kernel_gives_the_numpy_numbers() -> None:
    from reactdsl.control import native

    if native.library() is None:
        pytest.skip("no C kernels on this machine")
    rng = np.random.default_rng(5)
    accel = rng.uniform(0.1, 5.0, 9)
    ns = NullSpace(accel)
    ns.update(rng.normal(size=(3, 9)))
    rows = rng.normal(size=(6, 9))
    rows[0] = 0.0                                 # a zero row: capacity 0 both ways
    np.testing.assert_allclose(ns.capacity(rows), ns.capacity_numpy(rows), rtol=1e-12,
                               atol=1e-14)


def test_the_projector_is_kept_within_a_mode_and_renewed_on_a_new_one() -> None:
    from reactdsl.control.capacity import REFRESH

    ns = NullSpace(np.ones(2))
    ns.update(np.array([[1.0, 0.0]]), key=0)
    first = ns.projector
    for _ in range(REFRESH - 1):
        ns.update(np.array([[0.0, 1.0]]), key=0)
    assert ns.projector is first                  # kept: P turns slowly with q
    ns.update(np.array([[0.0, 1.0]]), key=1)
    np.testing.assert_allclose(ns.projector, [[1.0, 0.0], [0.0, 0.0]], atol=1e-12)


def test_entries_zero_but_for_rounding_do_not_move_the_capacity() -> None:
    # a collision row's entry on a joint both bodies share is J_a − J_b = 0 exactly in one
    # implementation and ±1e-17 in another; its sign must not change the sign(j_s)
    # candidate (it would add or drop a whole column of P: measured on dual, a 1 %
    # different capacity and a collision row's right-hand side 3e-3 apart)
    from reactdsl.control import native

    rng = np.random.default_rng(11)
    n = 6
    accel = rng.uniform(0.5, 4.0, n)
    ns = NullSpace(accel)
    ns.update(rng.normal(size=(2, n)))
    rows = rng.normal(size=(200, n))
    rows[:, 4] = 0.0
    exact = ns.capacity_numpy(rows)
    noisy = rows.copy()
    noisy[:, 4] = 1e-17 * rng.choice([-1.0, 1.0], size=200)
    np.testing.assert_allclose(ns.capacity_numpy(noisy), exact, rtol=1e-12)
    if native.library() is not None:
        np.testing.assert_allclose(ns.capacity(noisy), exact, rtol=1e-12)


def test_rows_the_equalities_fix_are_flagged_alike_by_kernel_and_numpy() -> None:
    from reactdsl.control import native

    # x1 rests (an equality fixes it), x0 and x2 are coupled: x2 = x0
    accel = np.array([2.0, 3.0, 1.0])
    ns = NullSpace(accel)
    ns.update(np.array([[0.0, 1.0, 0.0], [1.0, 0.0, -1.0]]))
    rows = np.array([[0.0, 1.0, 0.0],      # the resting coordinate: fixed
                     [1.0, 0.0, 0.0],      # moves (with x2)
                     [1.0, 0.0, -1.0],     # in the equalities' row space: fixed
                     [0.0, 0.0, 0.0]])     # no gradient: fixed
    fixed = np.zeros(4, dtype=bool)
    ns.capacity_numpy(rows, fixed)
    assert fixed.tolist() == [True, False, True, True]
    if native.library() is not None:
        kernel = np.zeros(4, dtype=bool)
        np.testing.assert_allclose(ns.capacity(rows, kernel), ns.capacity_numpy(rows))
        assert kernel.tolist() == fixed.tolist()
    free = NullSpace(accel)
    free.update(np.zeros((0, 3)))
    fixed[:] = True
    free.capacity(rows, fixed)
    assert fixed.tolist() == [False, False, False, True]   # only the row without gradient
