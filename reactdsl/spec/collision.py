"""Collision avoidance settings.

Every pair of bodies not in contact in a mode keeps ``distance ≥ margin`` (m). Pairs farther
apart than ``activation_distance`` contribute no row that step. A pair entry names two bodies:
a robot (all its links), 'robot/link', an object or an obstacle. ``exclude`` drops pairs;
``include`` adds pairs that a default rule would drop (adjacent links, the same robot's links).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from .common import NonNegFloat, PositiveFloat, Ref, Strict

Pair = Annotated[list[Ref], Field(min_length=2, max_length=2)]


class CollisionSpec(Strict):
    margin: NonNegFloat = Field(default=0.02, description="Minimum distance (m).")
    activation_distance: PositiveFloat = Field(default=0.2, description="Pairs beyond: no row.")
    time_constant_s: PositiveFloat | None = Field(
        default=None, description="τ of the collision rows' damped dynamics (s); null: the "
        "controller's. A longer one brakes earlier, which keeps the rows feasible at speed.")
    self_collision: bool = Field(default=False, description="Check a robot's links pairwise.")
    exclude: list[Pair] = Field(default_factory=list)
    include: list[Pair] = Field(default_factory=list)
