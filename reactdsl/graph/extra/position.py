"""``position``: ``lower ≤ R_refᵀ (p_f − p_ref) ≤ upper`` componentwise (m); a null bound is
free and lower = upper is an equality."""

from __future__ import annotations

from ...spec.constraints import PositionConstraint
from ..constraint import Constraint
from ..rotations import relative
from ..symbols import SymbolicWorld
from ._rows import bounded


def position(sw: SymbolicWorld, c: PositionConstraint, name: str) -> list[Constraint]:
    p, _ = relative(*sw.pose(c.relative_to), *sw.pose(c.frame))
    lower = c.lower or [None, None, None]
    upper = c.upper or [None, None, None]
    return bounded(name, "position", [p[k] for k in range(3)], list(lower), list(upper))
