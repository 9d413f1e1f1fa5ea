"""Grasp constraints: the handle H(q) sits at the grasp pose T_g in the gripper frame G(q).

With ``(p, R) = G⁻¹ H`` (handle in gripper coordinates): ``p − p_g = 0`` (m) and
``θ · axis = 0`` for ``E = R_gᵀ R`` (six equalities; ``rotations.rotation_error``). With
``free_axis`` a, the rotation about a is free: only the two components of ``E e_a``
orthogonal to a must vanish (five rows, scaled to the angle: ``rotations.direction_error``).
A companion inequality rules out the flipped solution (``rotations.not_flipped``).
The object then moves with the gripper: no extra velocity constraint is needed, because the
equality's damped dynamics already hold the relative velocity at zero.
"""

from __future__ import annotations

import casadi as ca

from ..spec.grasp import Grasp
from ..world.transforms import se3
from .constraint import Constraint
from .rotations import AXES, direction_error, not_flipped, relative, rotation_error
from .symbols import SymbolicWorld


def grasp_constraints(sw: SymbolicWorld, g: Grasp) -> list[Constraint]:
    pg, rg = sw.pose(g.gripper)
    ph, rh = sw.pose(g.handle)
    p, r = relative(pg, rg, ph, rh)
    m = se3(g)
    e = sw.constant(m.rotation).T @ r
    if g.free_axis is None:
        rot, flip = rotation_error(e), not_flipped(e)
    else:
        a = AXES[g.free_axis]
        rot = direction_error(e, a)
        flip = -e[a, a]  # the free axis must not point backwards
    return [Constraint(g.label, ca.vertcat(p - sw.constant(m.translation), rot), True,
                       source="grasp"),
            Constraint(f"{g.label}/not_flipped", flip, False, source="grasp")]
