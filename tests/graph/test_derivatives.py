"""J, ḟ and f̈₀ of every mode's stack against finite differences, time terms included."""

from __future__ import annotations

import numpy as np
import pytest

from reactdsl.graph.derivatives import derivative_function


def _fn(b, mode: int):
    return derivative_function(b.sw, f"m{mode}", b.lib.of(mode, level="position", bounds=False),
                               b.lib.of(mode, level="velocity", bounds=False))


def _along(fn, q, qd, t, h, out):
    """Output ``out`` on the straight line q + h q̇, t + h (so q̈ = 0)."""
    return np.asarray(fn(q + h * qd, qd, t + h)[out]).ravel()


@pytest.mark.parametrize("name", ["lever", "dual", "delta", "pr2"])
def test_derivatives_match_finite_differences(built, name: str) -> None:
    b = built(name)
    rng = np.random.default_rng(1)
    for mode in range(0, len(b.graph.modes), max(1, len(b.graph.modes) // 4)):
        fn = _fn(b, mode)
        q = b.world.neutral() + rng.uniform(-0.3, 0.3, b.world.nq)
        qd = rng.uniform(-0.5, 0.5, b.world.nq)
        t = float(rng.uniform(0.0, 5.0))
        f, jac, fd, fdd0, g, big_g, gd0 = (np.asarray(x) for x in fn(q, qd, t))
        h = 1e-5
        fd_num = (_along(fn, q, qd, t, h, 0) - _along(fn, q, qd, t, -h, 0)) / (2 * h)
        np.testing.assert_allclose(fd.ravel(), fd_num, rtol=1e-6, atol=1e-7)
        h2 = 1e-3  # the log-map rotation rows curve strongly near 180°: roundoff at 1e-4
        fdd_num = (_along(fn, q, qd, t, h2, 0) - 2 * f.ravel() + _along(fn, q, qd, t, -h2, 0)
                   ) / h2**2
        np.testing.assert_allclose(fdd0.ravel(), fdd_num, rtol=1e-4, atol=1e-5)
        for k in range(b.world.nq):
            e = np.zeros(b.world.nq)
            e[k] = h
            col = (np.asarray(fn(q + e, qd, t)[0]) - np.asarray(fn(q - e, qd, t)[0])) / (2 * h)
            np.testing.assert_allclose(jac[:, k], col.ravel(), rtol=1e-6, atol=1e-7)
        if g.size:
            gd_num = (_along(fn, q, qd, t, h, 4) - _along(fn, q, qd, t, -h, 4)) / (2 * h)
            np.testing.assert_allclose(gd0.ravel(), gd_num, rtol=1e-6, atol=1e-7)
            for k in range(b.world.nq):
                e = np.zeros(b.world.nq)
                e[k] = h
                col = (np.asarray(fn(q, qd + e, t)[4]) - np.asarray(fn(q, qd - e, t)[4])) / (2 * h)
                np.testing.assert_allclose(big_g[:, k], col.ravel(), rtol=1e-6, atol=1e-7)


def test_moving_surface_has_time_terms(built) -> None:
    """On the delta's rotating carriers the placement rows depend on t explicitly."""
    b = built("delta")
    fn = _fn(b, b.graph.start)
    q = b.world.neutral()
    qd = np.zeros(b.world.nq)
    fd = np.asarray(fn(q, qd, 1.0)[2]).ravel()
    g = np.asarray(fn(q, qd, 1.0)[4]).ravel()
    assert np.abs(fd).max() > 1e-3, "ḟ at q̇ = 0 must carry ∂f/∂t of the moving surfaces"
    assert np.abs(g).max() > 1e-3, "no-slip rows at q̇ = 0 must see the surface velocity"
