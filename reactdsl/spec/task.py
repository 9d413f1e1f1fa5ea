"""The root of a task file."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, PrivateAttr

from .collision import CollisionSpec
from .common import Name, Strict
from .constraints import ConstraintSpec
from .controller import ControllerSpec
from .errors import PathT
from .frame import FrameSpec
from .goal import Goal, Start
from .grasp import Grasp
from .learning import LearningSpec
from .loops import Loop
from .objects import ObjectSpec
from .obstacle import Obstacle
from .robot import Robot
from .rules import Rules


class TaskSpec(Strict):
    """A manipulation task: what must hold, never how to move. Units: SI and radians."""

    version: Literal[1] = Field(default=1, description="DSL version of this file.")
    name: Name
    description: str = ""
    robots: list[Robot] = Field(min_length=1)
    frames: list[FrameSpec] = Field(default_factory=list)
    objects: list[ObjectSpec] = Field(default_factory=list)
    grasps: list[Grasp] = Field(default_factory=list)
    obstacles: list[Obstacle] = Field(default_factory=list)
    constraints: list[ConstraintSpec] = Field(default_factory=list)
    loops: list[Loop] = Field(default_factory=list)
    collision: CollisionSpec = Field(default_factory=CollisionSpec)
    rules: Rules = Field(default_factory=Rules)
    start: Start
    goal: Goal
    controller: ControllerSpec = Field(default_factory=ControllerSpec)
    learning: LearningSpec = Field(default_factory=LearningSpec)

    _source: tuple[str, Any] | None = PrivateAttr(default=None)
    """(file name, ``yaml_loader.Located``) when loaded from text; positions for later stages."""

    def locate(self, path: PathT) -> tuple[str, int, int] | None:
        """(file, line, column) of the value at ``path`` — or of its closest ancestor written in
        the file — so that compile-stage errors point where loading errors do; None for a task
        built in memory."""
        if self._source is None:
            return None
        name, located = self._source
        return (name, *located.position(path))
