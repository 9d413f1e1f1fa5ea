"""``distance``: ``min ≤ ‖p_a − p_b‖ ≤ max`` (m), written on the squared distance d² so the
rows stay smooth at d = 0: ``min² − d² ≤ 0``, ``d² − max² ≤ 0`` (min = max: ``d² − min² = 0``)."""

from __future__ import annotations

import casadi as ca

from ...spec.constraints import DistanceConstraint
from ..constraint import Constraint
from ..symbols import SymbolicWorld
from ._rows import bounded


def distance(sw: SymbolicWorld, c: DistanceConstraint, name: str) -> list[Constraint]:
    d = sw.pose(c.a)[0] - sw.pose(c.b)[0]
    d2 = ca.dot(d, d)
    return bounded(name, "distance", [d2], [_square(c.min)], [_square(c.max)])


def _square(v: float | None) -> float | None:
    return None if v is None else v * v
