"""Rules that filter the product of object states into the modes of the graph."""

from __future__ import annotations

from pydantic import Field

from .common import Strict

HELD = "held"
"""The state word that means 'in any grasp' in mode conditions; no placement may use it."""


class Rules(Strict):
    """``max_held``: at most this many objects grasped at once (``null``: no limit). A gripper
    always holds at most one object; each object at most its ``max_grasps`` grippers."""

    max_held: int | None = Field(default=1, ge=1)
