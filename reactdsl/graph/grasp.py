"""Grasp constraints: the handle H(q) sits at the grasp pose T_g in the gripper frame G(q).

With ``(p, R) = G⁻¹ H`` (handle in gripper coordinates): ``p − p_g = 0`` (m) and
``½ vee(E − Eᵀ) = 0`` for ``E = R_gᵀ R`` (six equalities). With ``free_axis`` a, the rotation
about a is free: only the two components of ``E e_a`` orthogonal to a must vanish (five rows).
A companion inequality rules out the flipped solution (``rotations.not_flipped``).
The object then moves with the gripper: no extra velocity constraint is needed, because the
equality's damped dynamics already hold the relative velocity at zero.
"""

from __future__ import annotations

import casadi as ca

from ..spec.grasp import Grasp
from ..world.transforms import se3
from .constraint import Constraint
from .rotations import AXES, not_flipped, relative, vee_error
from .symbols import SymbolicWorld


def grasp_constraints(sw: SymbolicWorld, g: Grasp) -> list[Constraint]:
    pg, rg = sw.pose(g.gripper)
    ph, rh = sw.pose(g.handle)
    p, r = relative(pg, rg, ph, rh)
    m = se3(g)
    e = sw.constant(m.rotation).T @ r
    if g.free_axis is None:
        rot, flip = vee_error(e), not_flipped(e)
    else:
        a = AXES[g.free_axis]
        rot = ca.vertcat(*[e[k, a] for k in range(3) if k != a])
        flip = -e[a, a]  # the free axis must not point backwards
    return [Constraint(g.label, ca.vertcat(p - sw.constant(m.translation), rot), True,
                       source="grasp"),
            Constraint(f"{g.label}/not_flipped", flip, False, source="grasp")]
