"""``orientation``: the angle θ between the frame's rotation in ``relative_to`` and the target
is at most ``max_angle``: ``cos(max_angle) − cos θ ≤ 0`` with ``cos θ = (tr E − 1)/2`` and
``E = R_targetᵀ R_refᵀ R_f``. With ``max_angle = 0`` it is the equality ``θ · axis(E) = 0`` (rad)
(three rows with a full-rank Jacobian; the angle itself has no gradient at 0)."""

from __future__ import annotations

import math

import numpy as np

from ...spec.common import PoseFields
from ...spec.constraints import OrientationConstraint
from ...world.transforms import rotation
from ..constraint import Constraint
from ..rotations import cos_angle, not_flipped, relative, rotation_error
from ..symbols import SymbolicWorld


def orientation(sw: SymbolicWorld, c: OrientationConstraint, name: str) -> list[Constraint]:
    _, r = relative(*sw.pose(c.relative_to), *sw.pose(c.frame))
    target = rotation(PoseFields(rpy=c.rpy, quat=c.quat).rotation_rpy())
    e = sw.constant(np.asarray(target)).T @ r
    if c.max_angle == 0:
        return [Constraint(name, rotation_error(e), True, source="constraint:orientation"),
                Constraint(f"{name}/not_flipped", not_flipped(e), False,
                           source="constraint:orientation")]
    return [Constraint(name, math.cos(c.max_angle) - cos_angle(e), False,
                       source="constraint:orientation")]
