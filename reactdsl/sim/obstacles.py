"""Obstacles that appear at run time: their collision rows enter every controller from then on.

``with_obstacle(world, spec)`` is the world with the obstacle's geometry added (static: at its
pose in ``parent``, a fixed frame or the world). ``plan`` of that world checks it against every
robot link and every object in every mode — an obstacle that appears has no contacts — and the
controller's ``CollisionRows`` are rebuilt from it (a one-off cost of about the controller's
construction, not a per-step one). Moving obstacles are declared in the task file instead.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import pinocchio as pin

from ..control.collision import CollisionRows
from ..control.controller import Controller
from ..errors import ReactdslError
from ..graph.collision_pairs import collision_plan
from ..graph.modes import ModeGraph
from ..spec.obstacle import Obstacle
from ..world.assemble import World, _shape, _static_pose
from ..world.transforms import se3


class ObstacleError(ReactdslError, ValueError):
    """The obstacle cannot be added (invalid description, name taken, moving parent)."""


def parse_obstacle(description: dict[str, Any] | Obstacle) -> Obstacle:
    """An obstacle in the task file's syntax, e.g. ``{"name": "box", "xyz": [0.4, 0, 0.3],
    "geometry": [{"box": [0.1, 0.1, 0.1]}]}``, validated like one."""
    if isinstance(description, Obstacle):
        return description
    from pydantic import ValidationError

    try:
        return Obstacle.model_validate(description)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise ObstacleError(f"obstacle: {where}: {first['msg']}") from None


def with_obstacle(world: World, obstacle: Obstacle) -> World:
    """A copy of ``world`` whose geometry also holds ``obstacle`` (body name = its name)."""
    if obstacle.name in set(world.geometry_owner.values()):
        raise ObstacleError(f"obstacle: a body named '{obstacle.name}' exists already")
    if world.frames.moves(obstacle.parent):
        raise ObstacleError(f"obstacle '{obstacle.name}': parent '{obstacle.parent}' moves; "
                            f"declare moving obstacles in the task file")
    base = _static_pose(world.frames, obstacle.parent, f"obstacle '{obstacle.name}'")
    geometry = world.geometry.copy()
    owner = dict(world.geometry_owner)
    for k, g in enumerate(obstacle.geometry):
        name = f"{obstacle.name}/geom{k}"
        geometry.addGeometryObject(
            pin.GeometryObject(name, 0, 0, base * se3(obstacle) * se3(g), _shape(g)))
        owner[name] = obstacle.name
    return replace(world, geometry=geometry, geometry_owner=owner)


def collision_rows(world: World, graph: ModeGraph, *, link_shapes: str = "capsule"
                   ) -> CollisionRows:
    spec = world.task.collision
    return CollisionRows(world, collision_plan(world), graph, spec.margin, spec.activation_distance,
                         link_shapes=link_shapes)


def add_to_controller(controller: Controller, world: World) -> None:
    """Replace the controller's collision rows by those of ``world`` (pair ids change, so the
    drift observer and the midpoint memory start afresh)."""
    controller.use_collisions(collision_rows(world, controller.compiled.graph))
