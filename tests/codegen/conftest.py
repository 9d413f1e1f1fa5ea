"""Shared fixtures: small CasADi functions and an isolated cache folder."""

from __future__ import annotations

import casadi as ca
import pytest


@pytest.fixture
def cache_root(tmp_path, monkeypatch):
    """A fresh cache folder, also set as ``$REACTDSL_CACHE``."""
    root = tmp_path / "cache"
    monkeypatch.setenv("REACTDSL_CACHE", str(root))
    return root


def controller_function(name: str = "m3", nq: int = 3) -> ca.Function:
    """``(q, qd, t) -> (f, J, fd, fdd0)`` of a small time-varying constraint (docs/architecture.md,
    "Derivatives")."""
    q, qd, t = ca.SX.sym("q", nq), ca.SX.sym("qd", nq), ca.SX.sym("t")
    f = ca.vertcat(ca.sin(q[0]) * ca.cos(t) - q[1] ** 2, q[1] * q[2] + t ** 2, ca.exp(q[0] * t))
    z, zd = ca.vertcat(q, t), ca.vertcat(qd, 1)
    fd = ca.jtimes(f, z, zd)
    fdd0 = ca.jtimes(fd, z, zd)
    return ca.Function(name, [q, qd, t], [f, ca.jacobian(f, q), fd, fdd0],
                       ["q", "qd", "t"], ["f", "J", "fd", "fdd0"])


def sparse_function(name: str = "sp") -> ca.Function:
    """Matrix input, outputs with structural zeros (a diagonal, a sparse row, a Hessian)."""
    x, a = ca.SX.sym("x", 4), ca.SX.sym("a", 2, 3)
    d = ca.diag(ca.vertcat(x[0] * x[1], ca.sin(x[2]), x[3]))
    row = ca.SX(1, 5)
    row[0, 1] = x[0] * a[1, 2]
    row[0, 4] = a[0, 0] + x[3]
    h = ca.hessian(x[0] ** 2 * x[1] + ca.cos(x[3]), x)[0]
    return ca.Function(name, [x, a], [d, row, h, a @ ca.vertcat(x[0], x[1], x[2])],
                       ["x", "a"], ["d", "row", "h", "ax"])


@pytest.fixture
def functions() -> dict[str, ca.Function]:
    """Original task-file names → functions."""
    return {"mode 3": controller_function(), "sparse-outputs": sparse_function()}


@pytest.fixture
def make_controller():
    """The factory :func:`controller_function`."""
    return controller_function


@pytest.fixture
def make_sparse():
    """The factory :func:`sparse_function`."""
    return sparse_function
