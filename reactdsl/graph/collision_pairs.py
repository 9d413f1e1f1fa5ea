"""Which bodies keep ``distance ≥ margin`` in which mode (docs/dsl.md, "Which pairs each
mode checks").

Bodies are robot links ('robot/link'), objects and obstacles (anything with geometry); a
named part of an obstacle is a body of its own ('bin/floor').
Checked pairs: links of different robots, links × objects, links × obstacles, objects ×
objects, objects × obstacles; a robot's own links only with ``collision.self_collision``
(never adjacent links). ``collision.exclude`` removes pairs and ``collision.include`` adds
them in every mode. Per mode, pairs that are or are about to be in contact are dropped: a
held object and its gripper's link plus the grasp's ``contacts``; a placed object and its
placement's ``support``; a held object and the supports of all its placements (placing ends
in contact); any object and the touching bodies of every free gripper that has a grasp on it
(a pick, the second hand of a handover and the retreat after a release happen in contact).

Of these, a held object and the supports of its placements are the mode's touch pairs
(``touch``): they may touch but not pass through each other, so the controller checks them
with a contact allowance instead of leaving them out (``control.collision``): a part carried
over a table must not go into it on the way to where it is set down.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from ..spec.grasp import Grasp
from ..world.assemble import World
from .modes import Mode

Pair = tuple[str, str]


def _pair(a: str, b: str) -> Pair:
    return (a, b) if a < b else (b, a)


@dataclass
class CollisionPlan:
    bodies: dict[str, str]
    """Body name -> kind: 'link:<robot>', 'object' or 'obstacle'."""
    base: set[Pair]
    """Pairs checked in every mode before contact exclusions."""

    def expand(self, ref: str) -> set[str]:
        """Bodies a DSL collision reference names (a robot means all its links, an obstacle
        also its named parts 'obstacle/part')."""
        out = {b for b, k in self.bodies.items() if k == f"link:{ref}"
               or (k == "obstacle" and b.startswith(f"{ref}/"))}
        return out | {ref} if ref in self.bodies else out

    def touching(self, world: World, grasp: Grasp) -> set[str]:
        """Bodies of the gripper that touch the object in ``grasp``: the links on the
        gripper frame's joint (they carry the fingers) and the grasp's ``contacts``."""
        robot = grasp.gripper.split("/", 1)[0]
        joint = world.model.frames[world.frame_id(grasp.gripper)].parentJoint
        out = {b for b, kind in self.bodies.items() if kind == f"link:{robot}"
               and world.model.frames[world.frame_id(b)].parentJoint == joint}
        for ref in grasp.contacts:
            out |= self.expand(ref)
        return out

    def _held_supports(self, world: World, mode: Mode) -> set[Pair]:
        """Each held object × the supports of all its placements (placing ends in contact)."""
        objects = {o.name: o for o in world.task.objects}
        return {_pair(obj, b) for obj, state in mode.states if isinstance(state, frozenset)
                for pl in objects[obj].placements.values() for ref in pl.support
                for b in self.expand(ref)}

    def touch(self, world: World, mode: Mode) -> list[Pair]:
        """Pairs left out of ``pairs`` that may touch but not overlap in ``mode``: each held
        object and the supports of all its placements (checked pairs of ``base``)."""
        return sorted(self._held_supports(world, mode) & self.base)

    def pairs(self, world: World, mode: Mode) -> list[Pair]:
        drop: set[Pair] = set()
        objects = {o.name: o for o in world.task.objects}
        busy = {world.task.grasps[i].gripper for i, g in enumerate(world.task.grasps)
                if g.label in mode.grasps()}
        # a held object may touch where it can be put down (``touch`` checks those)
        drop |= self._held_supports(world, mode)
        for obj, state in mode.states:
            if isinstance(state, frozenset):
                for g in world.task.grasps:
                    if g.label in state:
                        drop |= {_pair(obj, b) for b in self.touching(world, g)}
            else:
                for ref in objects[obj].placements[state].support:
                    drop |= {_pair(obj, b) for b in self.expand(ref)}
            # a free gripper may touch what it can grasp: the approach to a grasp (a pick
            # or the second hand of a handover) ends in contact, which a margin would forbid
            for g in world.task.grasps:
                if g.object == obj and g.gripper not in busy:
                    drop |= {_pair(obj, b) for b in self.touching(world, g)}
        return sorted(self.base - drop)


def collision_plan(world: World) -> CollisionPlan:
    """The mode-independent part of the collision pairs."""
    bodies: dict[str, str] = {}
    robots = {r.name for r in world.task.robots}
    objects = {o.name for o in world.task.objects}
    for body in world.geometry_owner.values():
        head = body.split("/", 1)[0]
        if body in objects:
            bodies[body] = "object"
        elif "/" in body and head in robots:
            bodies[body] = f"link:{head}"
        else:
            bodies[body] = "obstacle"
    cplan = CollisionPlan(bodies, set())
    adjacent = _adjacent_links(world)
    spec = world.task.collision
    for a, b in itertools.combinations(sorted(bodies), 2):
        ka, kb = bodies[a], bodies[b]
        if ka == kb == "obstacle":
            continue
        if ka == kb and ka.startswith("link:"):
            if not spec.self_collision or _pair(a, b) in adjacent:
                continue
        cplan.base.add(_pair(a, b))
    for refs in spec.exclude:
        cplan.base -= {_pair(x, y) for x in cplan.expand(refs[0]) for y in cplan.expand(refs[1])
                       if x != y}
    for refs in spec.include:
        cplan.base |= {_pair(x, y) for x in cplan.expand(refs[0]) for y in cplan.expand(refs[1])
                       if x != y}
    return cplan


def _adjacent_links(world: World) -> set[Pair]:
    """Links on the same joint or on a joint and its parent joint."""
    model = world.model
    link_joint = {}
    for body, _ in ((b, None) for b in set(world.geometry_owner.values())):
        if model.existFrame(body):
            link_joint[body] = model.frames[model.getFrameId(body)].parentJoint
    out = set()
    for a, b in itertools.combinations(sorted(link_joint), 2):
        ja, jb = link_joint[a], link_joint[b]
        if ja == jb or model.parents[ja] == jb or model.parents[jb] == ja:
            out.add(_pair(a, b))
    return out
