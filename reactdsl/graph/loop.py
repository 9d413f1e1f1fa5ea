"""Loop closures of closed kinematic chains, active in every mode.

``point``: ``p_a − p_b = 0`` (3 rows, m). ``frame``: also ``½ vee(R_aᵀ R_b − R_bᵀ R_a) = 0``.
"""

from __future__ import annotations

import casadi as ca

from ..spec.loops import Loop
from .constraint import Constraint
from .rotations import not_flipped, rotation_error
from .symbols import SymbolicWorld


def loop_constraints(sw: SymbolicWorld, loop: Loop, index: int) -> list[Constraint]:
    pa, ra = sw.pose(loop.a)
    pb, rb = sw.pose(loop.b)
    name = loop.name or f"loop{index}"
    if loop.type == "point":
        return [Constraint(name, pa - pb, True, source="loop")]
    e = ra.T @ rb
    return [Constraint(name, ca.vertcat(pa - pb, rotation_error(e)), True, source="loop"),
            Constraint(f"{name}/not_flipped", not_flipped(e), False, source="loop")]
