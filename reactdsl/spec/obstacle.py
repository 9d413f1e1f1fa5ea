"""Obstacles: fixed or frame-attached geometry that every controller keeps clear of. An
obstacle is one collision body, except its named primitives, which are bodies of their own
('obstacle/part')."""

from __future__ import annotations

from pydantic import Field

from .common import Name, PoseFields
from .geometry import Geometry


class ObstaclePart(Geometry):
    """A primitive of an obstacle; a named one is a collision body of its own,
    ``obstacle/name``, so that a placement's ``support`` can exempt just that part (the floor
    of a bin, not its walls)."""

    name: Name | None = Field(default=None, description=(
        "Makes this primitive the collision body 'obstacle/name' (e.g. for 'support')."))


class Obstacle(PoseFields):
    """Geometry at the inline pose in ``parent`` (moves with it if the frame moves)."""

    name: Name
    parent: str = Field(default="world", description="'world' or a frame name.")
    geometry: list[ObstaclePart] = Field(min_length=1)
