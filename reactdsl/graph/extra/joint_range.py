"""``joint_range``: ``min ≤ q_j ≤ max`` for one coordinate (rad or m) in the selected modes."""

from __future__ import annotations

from ...spec.constraints import JointRangeConstraint
from ..constraint import Constraint
from ..symbols import SymbolicWorld
from ._rows import bounded


def joint_range(sw: SymbolicWorld, c: JointRangeConstraint, name: str) -> list[Constraint]:
    i = sw.world.index(c.joint)
    return bounded(name, "joint_range", [sw.q[i]], [c.min], [c.max])
