"""Joint limits: position bounds ``lower ≤ q_i ≤ upper`` (rad or m) and velocity bounds
``|q̇_i| ≤ v_i`` (velocity level). Both concern one coordinate each, so the controller turns
them into box bounds on q̈ rather than QP rows; the expressions are kept for checking."""

from __future__ import annotations

import casadi as ca

from .constraint import Constraint
from .symbols import SymbolicWorld


def position_limits(sw: SymbolicWorld) -> Constraint:
    rows, bounds = [], []
    for i, c in enumerate(sw.world.coordinates):
        if not c.bounded:
            continue
        rows += [sw.q[i] - c.upper, c.lower - sw.q[i]]
        bounds += [(i, c.upper, 1), (i, c.lower, -1)]
    return Constraint("position_limits", ca.vertcat(*rows) if rows else ca.SX(0, 1), False,
                      source="limits", bounds=tuple(bounds))


def velocity_limits(sw: SymbolicWorld) -> Constraint:
    rows, bounds = [], []
    for i, c in enumerate(sw.world.coordinates):
        rows += [sw.qd[i] - c.velocity, -c.velocity - sw.qd[i]]
        bounds += [(i, c.velocity, 1), (i, -c.velocity, -1)]
    return Constraint("velocity_limits", ca.vertcat(*rows), False, level="velocity",
                      source="limits", bounds=tuple(bounds))
