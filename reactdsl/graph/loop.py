"""Loop closures of closed kinematic chains, active in every mode.

``point``: ``p_a − p_b = 0`` (3 rows, m). ``frame``: also ``½ vee(R_aᵀ R_b − R_bᵀ R_a) = 0``.
"""

from __future__ import annotations

import casadi as ca

from ..spec.loops import Loop
from .constraint import Constraint
from .rotations import vee_error
from .symbols import SymbolicWorld


def loop_constraint(sw: SymbolicWorld, loop: Loop, index: int) -> Constraint:
    pa, ra = sw.pose(loop.a)
    pb, rb = sw.pose(loop.b)
    expr = pa - pb
    if loop.type == "frame":
        expr = ca.vertcat(expr, vee_error(ra.T @ rb))
    return Constraint(loop.name or f"loop{index}", expr, True, source="loop")
