"""Rules that filter the product of object states into the modes of the graph, and the state
conditions that select modes (``when.mode``, ``goal.mode``, ``rules.forbid``).

A **state condition** maps objects to states; a mode matches when every listed object's state
matches (and, for a list of states, when any one of them does). A state is

- a placement name: the object rests in that placement;
- a grasp label: that grasp holds the object, alone or together with others (a handover);
- ``a+b``: exactly the grasps ``a`` and ``b`` hold it (the two-hand grasp of a handover);
- ``held``: any grasp holds it.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from .common import Name, Strict

HELD = "held"
"""The state word that means 'in any grasp' in mode conditions; no placement may use it."""

GRASP_SET = "+"
"""Joins grasp labels into one grasp set: ``left_side+right_side``."""

StateRef = Annotated[str, Field(
    pattern=r"^[A-Za-z][A-Za-z0-9_\-]{0,63}(\+[A-Za-z][A-Za-z0-9_\-]{0,63})*$",
    description="A placement, a grasp label, 'held', or grasp labels joined by '+' (exactly "
    "that grasp set, e.g. a handover).")]

Condition = dict[Name, StateRef | Annotated[list[StateRef], Field(min_length=1)]]
"""object -> state, or object -> [states] (any of them)."""


class Rules(Strict):
    """``max_held``: at most this many objects grasped at once (``null``: no limit). A gripper
    always holds at most one object; each object at most its ``max_grasps`` grippers.
    ``forbid``: modes matching any of these state conditions are removed. ``take``: object ->
    placement -> the grasps (labels, or grippers 'robot/gripper') that may pick the object from
    that placement or put it there; placements not listed are unrestricted."""

    max_held: int | None = Field(default=1, ge=1)
    forbid: list[Condition] = Field(default_factory=list, description=(
        "State combinations that cannot exist (a box inside a closed drawer): each entry is a "
        "state condition; the modes it matches are removed."))
    take: dict[Name, dict[Name, Annotated[list[str], Field(min_length=1)]]] = Field(
        default_factory=dict, description=(
            "object -> placement -> grasp labels or 'robot/gripper' grippers that may take the "
            "object from that placement (and put it there)."))
