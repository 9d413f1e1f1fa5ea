"""``graph.json``: what the compiler derived, for people and for later stages.

Modes (their object states, active constraints and collision pairs), transitions, start and
goal modes, the layout of q with limits, and each constraint's rows, sense and level.
"""

from __future__ import annotations

import math
from typing import Any

from ..world.assemble import World
from .collision_pairs import CollisionPlan
from .modes import ModeGraph
from .stack import ConstraintLibrary

FORMAT = 1


def _num(x: float) -> float | None:
    return x if math.isfinite(x) else None


def graph_json(world: World, graph: ModeGraph, lib: ConstraintLibrary, collisions: CollisionPlan
               ) -> dict[str, Any]:
    def state(s):
        return sorted(s) if isinstance(s, frozenset) else s

    return {
        "format": FORMAT,
        "task": world.task.name,
        "coordinates": [
            {"name": c.name, "owner": c.owner_name, "kind": c.kind, "lower": _num(c.lower),
             "upper": _num(c.upper), "velocity": c.velocity, "acceleration": c.acceleration}
            for c in world.coordinates],
        "constraints": {
            name: {"rows": c.rows, "equality": c.equality, "level": c.level,
                   "source": c.source, "bound_rows": len(c.bounds)}
            for name, c in lib.constraints.items()},
        "modes": [
            {"index": m.index, "label": m.label,
             "states": {o: state(s) for o, s in m.states},
             "constraints": lib.stacks[m.index],
             "collision_pairs": [list(p) for p in collisions.pairs(world, m)],
             "touch_pairs": [list(p) for p in collisions.touch(world, m)]}
            for m in graph.modes],
        "transitions": [list(t) for t in graph.transitions],
        "start": graph.start,
        "goal": {"modes": graph.goal, "region": lib.goal_region},
    }
