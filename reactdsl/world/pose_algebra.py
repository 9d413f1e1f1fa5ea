"""Rigid transforms as tuples of scalars, for compact symbolic expressions.

A :class:`Pose` is ``(R, p)`` with ``R`` a row-major 3x3 rotation (9 scalars) and ``p`` a
translation (3 scalars, metres). A scalar is a Python ``float`` (a known constant) or a
``casadi.SX`` expression. Products and sums skip exact zeros and ones, so composing a symbolic
pose with a constant axis-aligned placement (the common URDF case) costs no operations and the
generated expression graph stays small.

Composition: ``(R_a, p_a) * (R_b, p_b) = (R_a R_b, R_a p_b + p_a)``, i.e. ``aMc = aMb bMc``.
"""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

Scalar = float | ca.SX


class Pose(NamedTuple):
    """A rigid transform ``x_parent = R x_child + p``; ``R`` row-major, ``p`` in metres."""

    R: tuple[Scalar, ...]
    p: tuple[Scalar, ...]


IDENTITY = Pose((1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0))


def _num(x: Scalar) -> bool:
    return isinstance(x, float)


def mul(a: Scalar, b: Scalar) -> Scalar:
    """``a * b``, skipping products by the constants 0, 1 and -1."""
    for u, v in ((a, b), (b, a)):
        if _num(u):
            if u == 0.0:
                return 0.0
            if u == 1.0:
                return v
            if u == -1.0:
                return -v
    return a * b


def add(a: Scalar, b: Scalar) -> Scalar:
    """``a + b``, skipping the constant 0."""
    if _num(a) and a == 0.0:
        return b
    if _num(b) and b == 0.0:
        return a
    return a + b


def dot(xs: tuple[Scalar, ...], ys: tuple[Scalar, ...]) -> Scalar:
    """Inner product ``sum_k xs[k] ys[k]`` with zero-skipping."""
    acc: Scalar = 0.0
    for x, y in zip(xs, ys, strict=True):
        acc = add(acc, mul(x, y))
    return acc


def compose(a: Pose, b: Pose) -> Pose:
    """``a * b = (R_a R_b, R_a p_b + p_a)``."""
    rows = [a.R[3 * i : 3 * i + 3] for i in range(3)]
    cols = [b.R[j::3] for j in range(3)]
    R = tuple(dot(rows[i], cols[j]) for i in range(3) for j in range(3))
    p = tuple(add(dot(rows[i], b.p), a.p[i]) for i in range(3))
    return Pose(R, p)


def snap(x: float, tol: float) -> float:
    """Round ``x`` to 0, 1 or -1 when it is within ``tol`` of one (cos(pi/2) = 6e-17 -> 0)."""
    for v in (0.0, 1.0, -1.0):
        if abs(x - v) < tol:
            return v
    return float(x)


def constant_pose(R: np.ndarray, p: np.ndarray, tol: float = 1e-12) -> Pose:
    """A constant pose from a numeric rotation ``R`` (3x3) and translation ``p`` (3,)."""
    return Pose(
        tuple(snap(float(x), tol) for x in np.asarray(R).reshape(9)),
        tuple(snap(float(x), tol) for x in np.asarray(p).reshape(3)),
    )


def axis_rotation(axis: np.ndarray, c: Scalar, s: Scalar) -> tuple[Scalar, ...]:
    """Rotation by angle θ about the unit ``axis`` (Rodrigues), with ``c = cos θ``, ``s = sin θ``.

    ``R = c I + (1 - c) a aᵀ + s [a]×``, i.e. ``R_ii = a_i² + (1 - a_i²) c`` and, for i ≠ j,
    ``R_ij = a_i a_j (1 - c) - s ε_ijk a_k``. Zero coefficients of an axis-aligned ``a`` drop out.
    """
    a = [float(x) for x in axis]
    omc = 1.0 - c
    eps = {(0, 1): (2, -1.0), (1, 0): (2, 1.0), (0, 2): (1, 1.0),
           (2, 0): (1, -1.0), (1, 2): (0, -1.0), (2, 1): (0, 1.0)}  # -ε_ijk a_k = sign * a_k
    R: list[Scalar] = []
    for i in range(3):
        for j in range(3):
            if i == j:
                R.append(add(a[i] * a[i], mul(1.0 - a[i] * a[i], c)))
            else:
                k, sign = eps[(i, j)]
                R.append(add(mul(a[i] * a[j], omc), mul(sign * a[k], s)))
    return tuple(R)


def rpy_rotation(roll: Scalar, pitch: Scalar, yaw: Scalar) -> tuple[Scalar, ...]:
    """``R = Rz(yaw) Ry(pitch) Rx(roll)`` (URDF / pinocchio ``rpyToMatrix`` convention)."""
    cr, sr, cp, sp, cy, sy = (ca.cos(roll), ca.sin(roll), ca.cos(pitch), ca.sin(pitch),
                              ca.cos(yaw), ca.sin(yaw))
    spc, sps = sp * cr, sp * sr
    return (cy * cp, cy * sps - sy * cr, cy * spc + sy * sr,
            sy * cp, sy * sps + cy * cr, sy * spc - cy * sr,
            -sp, cp * sr, cp * cr)


def to_casadi(pose: Pose) -> tuple[ca.SX, ca.SX]:
    """``(p, R)`` as a 3x1 and a 3x3 ``casadi.SX``."""
    p = ca.SX(3, 1)
    R = ca.SX(3, 3)
    for i in range(3):
        p[i] = pose.p[i]
        for j in range(3):
            R[i, j] = pose.R[3 * i + j]
    return p, R
