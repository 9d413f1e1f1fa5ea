"""Extra constraints of the DSL (``constraints:`` and goal regions), one module per kind."""

from __future__ import annotations

from ...spec.constraints import ConstraintBody
from ..constraint import Constraint
from ..symbols import SymbolicWorld
from .distance import distance
from .joint_range import joint_range
from .orientation import orientation
from .pointing import pointing
from .position import position
from .relative_pose import relative_pose

BUILDERS = {
    "position": position,
    "orientation": orientation,
    "relative_pose": relative_pose,
    "distance": distance,
    "pointing": pointing,
    "joint_range": joint_range,
}


def extra_constraints(sw: SymbolicWorld, body: ConstraintBody, name: str) -> list[Constraint]:
    """The rows of one extra constraint (any kind), named ``name``."""
    return BUILDERS[body.kind](sw, body.body, name)
