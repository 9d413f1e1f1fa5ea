"""Obstacles: fixed or frame-attached geometry that every controller keeps clear of."""

from __future__ import annotations

from pydantic import Field

from .common import Name, PoseFields
from .geometry import Geometry


class Obstacle(PoseFields):
    """Geometry at the inline pose in ``parent`` (moves with it if the frame moves)."""

    name: Name
    parent: str = Field(default="world", description="'world' or a frame name.")
    geometry: list[Geometry] = Field(min_length=1)
