"""``relative_pose``: the frame sits at the inline pose T in ``relative_to``: position
``R_refᵀ (p_f − p_ref) − p_T = 0`` (m) and rotation ``½ vee(E − Eᵀ) = 0``, E = R_Tᵀ R_refᵀ R_f."""

from __future__ import annotations

import casadi as ca

from ...spec.constraints import RelativePoseConstraint
from ...world.transforms import se3
from ..constraint import Constraint
from ..rotations import not_flipped, relative, rotation_error
from ..symbols import SymbolicWorld


def relative_pose(sw: SymbolicWorld, c: RelativePoseConstraint, name: str) -> list[Constraint]:
    p, r = relative(*sw.pose(c.relative_to), *sw.pose(c.frame))
    m = se3(c)
    e = sw.constant(m.rotation).T @ r
    expr = ca.vertcat(p - sw.constant(m.translation), rotation_error(e))
    return [Constraint(name, expr, True, source="constraint:relative_pose"),
            Constraint(f"{name}/not_flipped", not_flipped(e), False,
                       source="constraint:relative_pose")]
