"""``pointing``: the angle between the frame's axis u = R_f a (a in the frame's coordinates)
and the ray r = p_target − p_f is at most ``max_angle``:
``cos(max_angle) · √(r·r + ε²) − u·r ≤ 0`` (ε = 1 mm keeps it smooth when r → 0)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ...spec.constraints import PointingConstraint
from ..constraint import Constraint
from ..symbols import SymbolicWorld

NAMED = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}
EPS = 1e-3


def axis_vector(axis: str | list[float]) -> np.ndarray:
    """Unit vector of 'x', '-y', ... or an explicit direction."""
    if isinstance(axis, str):
        sign = -1.0 if axis.startswith("-") else 1.0
        return sign * np.asarray(NAMED[axis.lstrip("-")], dtype=float)
    a = np.asarray(axis, dtype=float)
    return a / np.linalg.norm(a)


def pointing(sw: SymbolicWorld, c: PointingConstraint, name: str) -> list[Constraint]:
    pf, rf = sw.pose(c.frame)
    pt, _ = sw.pose(c.target)
    u = rf @ sw.constant(axis_vector(c.axis))
    r = pt - pf
    expr = math.cos(c.max_angle) * ca.sqrt(ca.dot(r, r) + EPS**2) - ca.dot(u, r)
    return [Constraint(name, expr, False, source="constraint:pointing")]
