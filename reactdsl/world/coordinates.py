"""The flat configuration vector q of a task and the limits of each coordinate.

q stacks, in pinocchio joint order, every kept robot joint, the three coordinates of each
planar mobile base (x, y in m, yaw in rad), and every object coordinate (one for revolute and
prismatic objects; x, y, z, yaw, pitch, roll for free objects). Every world joint has one
coordinate, so pinocchio's q *is* this q and plain double integration ``q += q̇ dt`` is exact:
continuous URDF joints are modelled as unbounded revolute joints with one angle (not
pinocchio's cos/sin pair), and free objects as six one-DoF joints (not a quaternion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

Kind = Literal["revolute", "prismatic", "continuous"]
Owner = Literal["robot", "base", "object"]


@dataclass(frozen=True)
class Coordinate:
    """One entry of q: name, what owns it and its limits (rad or m, per s, per s²)."""

    name: str
    owner: Owner
    owner_name: str
    kind: Kind
    lower: float
    upper: float
    velocity: float
    acceleration: float

    @property
    def bounded(self) -> bool:
        return math.isfinite(self.lower) and math.isfinite(self.upper)

    @property
    def wraps(self) -> bool:
        """An unbounded angle (a continuous joint, a free base yaw): θ and θ + 2π are the
        same configuration, so a distance to a target angle is taken modulo 2π."""
        return not self.bounded and self.kind != "prismatic"
