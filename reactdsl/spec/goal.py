"""Start and goal: mode conditions (object -> state) and optional regions."""

from __future__ import annotations

from pydantic import Field, model_validator

from .common import Float, Name, Strict
from .constraints import ConstraintBody
from .rules import Condition, StateRef


class Start(Strict):
    """The start mode gives every movable object a state (a placement, a grasp label, or
    ``a+b`` for a two-hand grasp). ``q`` pins
    coordinates of the nominal start: 'robot/joint', 'robot/base_x' (``base_y``,
    ``base_yaw``) of a planar base, 'object' for a one-DoF object or 'object/x' (``y``,
    ``z``, ``yaw``, ``pitch``, ``roll``) for a free one. Random starts for training and
    evaluation are drawn in this mode."""

    mode: dict[Name, StateRef]
    q: dict[str, Float] = Field(default_factory=dict)


class Goal(Strict):
    """The goal set: every object listed is in that state (a state condition: a placement, a
    grasp, ``held``, ``a+b`` or a list of these), and every ``region`` constraint holds."""

    mode: Condition = Field(default_factory=dict)
    region: list[ConstraintBody] = Field(default_factory=list)

    @model_validator(mode="after")
    def _not_empty(self) -> Goal:
        if not self.mode and not self.region:
            raise ValueError("a goal needs a 'mode' condition, a 'region' or both")
        return self
