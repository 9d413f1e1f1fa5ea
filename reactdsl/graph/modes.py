"""Modes σ of the dynamic constraint graph and the transitions between them (paper §III).

A mode gives every movable object a state: one placement, or a set of grasps (two for a
handover). Modes are the product of object states, filtered by the rules: a gripper holds at
most one object, an object at most ``max_grasps`` grippers (each grasp of a mode uses a
distinct gripper), at most ``rules.max_held`` objects are held at once, and no mode matches a
``rules.forbid`` condition; objects placed on objects never rest on each other in a ring.

Transitions join modes that differ in one object's state by one physical event: picking
(placement → a single grasp), placing (a single grasp → placement), or a regrasp step of a
handover (a grasp set gains or loses exactly one grasp). Placement → placement and a swap of
one grasp for another are not single events, so they are no edges. ``rules.take`` restricts
which grasps may pick an object from a placement (or place it there).
"""

from __future__ import annotations

import itertools
from collections import deque
from dataclasses import dataclass, field

from ..spec.grasp import Grasp
from ..spec.rules import GRASP_SET, HELD, Condition
from ..spec.task import TaskSpec

ObjectState = str | frozenset[str]
"""A placement name, or the frozenset of grasp labels holding the object."""


@dataclass(frozen=True)
class Mode:
    """One mode: ``states[object]`` is a placement name or a frozenset of grasp labels."""

    index: int
    states: tuple[tuple[str, ObjectState], ...]

    def state(self, obj: str) -> ObjectState:
        return dict(self.states)[obj]

    def held(self) -> list[str]:
        return [o for o, s in self.states if isinstance(s, frozenset)]

    def grasps(self) -> list[str]:
        return sorted(g for _, s in self.states if isinstance(s, frozenset) for g in s)

    @property
    def label(self) -> str:
        """``lever=open, cube={left_top+right_side}``: a human-readable name."""
        parts = []
        for obj, s in self.states:
            parts.append(f"{obj}={'+'.join(sorted(s))}" if isinstance(s, frozenset)
                         else f"{obj}={s}")
        return ", ".join(parts) or "(no objects)"

    def matches(self, condition: Condition) -> bool:
        """Whether every ``object -> state`` of a DSL state condition holds in this mode (see
        ``spec.rules``): a placement name, a grasp label (held by, possibly with others),
        ``held``, ``a+b`` (exactly that grasp set), or a list of these (any)."""
        for obj, want in condition.items():
            options = want if isinstance(want, list) else [want]
            if not any(state_matches(self.state(obj), w) for w in options):
                return False
        return True


def state_matches(state: ObjectState, want: str) -> bool:
    """One object's state against one state word of a condition."""
    if isinstance(state, frozenset):
        if want == HELD:
            return True
        if GRASP_SET in want:
            return state == frozenset(want.split(GRASP_SET))
        return want in state
    return state == want


@dataclass
class ModeGraph:
    """All modes, the transitions (index pairs, i < j) and start/goal modes."""

    modes: list[Mode]
    transitions: list[tuple[int, int]]
    start: int
    goal: list[int]
    objects: list[str] = field(default_factory=list)

    def neighbours(self, i: int) -> list[int]:
        return sorted({b for a, b in self.transitions if a == i}
                      | {a for a, b in self.transitions if b == i})

    def distances_from(self, i: int) -> dict[int, int]:
        """Number of transitions from mode i to each reachable mode (breadth-first)."""
        dist = {i: 0}
        todo = deque([i])
        while todo:
            a = todo.popleft()
            for b in self.neighbours(a):
                if b not in dist:
                    dist[b] = dist[a] + 1
                    todo.append(b)
        return dist

    def find(self, condition: Condition) -> list[int]:
        return [m.index for m in self.modes if m.matches(condition)]


def _grasp_sets(grasps: list[Grasp], max_grasps: int) -> list[frozenset[str]]:
    out = []
    for k in range(1, max_grasps + 1):
        for combo in itertools.combinations(grasps, k):
            if len({g.gripper for g in combo}) == k:
                out.append(frozenset(g.label for g in combo))
    return out


def _is_event(a: ObjectState, b: ObjectState) -> bool:
    if isinstance(a, frozenset) and isinstance(b, frozenset):
        return len(a ^ b) == 1
    if isinstance(a, frozenset) != isinstance(b, frozenset):
        grasps = a if isinstance(a, frozenset) else b
        return len(grasps) == 1
    return False


def _taken_by(task: TaskSpec, obj: str, a: ObjectState, b: ObjectState) -> bool:
    """Whether ``rules.take`` lets the grasp of a pick/place event take ``obj`` from (or put
    it onto) the placement: placements not listed there are unrestricted."""
    placement, grasps = (b, a) if isinstance(a, frozenset) else (a, b)
    if isinstance(placement, frozenset) or not isinstance(grasps, frozenset):
        return True
    allowed = task.rules.take.get(obj, {}).get(placement)
    if allowed is None:
        return True
    gripper = {g.label: g.gripper for g in task.grasps}
    return any(g in allowed or gripper[g] in allowed for g in grasps)


def _rests_in_a_ring(task: TaskSpec, mode: Mode) -> bool:
    """Whether placed objects rest on each other in a ring (A on B on A): no such state."""
    objects = {o.name: o for o in task.objects}
    on: dict[str, str] = {}
    for obj, state in mode.states:
        if isinstance(state, frozenset):
            continue
        surface = (objects[obj].placements[state].surface or "").split("/", 1)[0]
        if surface in objects:
            on[obj] = surface
    for start in on:
        cur, seen = start, set()
        while cur in on and cur not in seen:
            seen.add(cur)
            cur = on[cur]
        if cur == start:
            return True
    return False


def expand(task: TaskSpec) -> ModeGraph:
    """Expand the task's object states and rules into the mode graph."""
    gripper_of = {g.label: g.gripper for g in task.grasps}
    objects = [o for o in task.objects if o.joint.dof > 0]
    names = [o.name for o in objects]
    choices: list[list[ObjectState]] = []
    for o in objects:
        mine = [g for g in task.grasps if g.object == o.name]
        choices.append([*o.placements, *_grasp_sets(mine, o.max_grasps)])
    modes: list[Mode] = []
    for combo in itertools.product(*choices):
        held = [s for s in combo if isinstance(s, frozenset)]
        if task.rules.max_held is not None and len(held) > task.rules.max_held:
            continue
        grippers = [gripper_of[g] for s in held for g in s]
        if len(grippers) != len(set(grippers)):
            continue
        mode = Mode(len(modes), tuple(zip(names, combo, strict=True)))
        if any(mode.matches(rule) for rule in task.rules.forbid) or _rests_in_a_ring(task, mode):
            continue
        modes.append(mode)
    transitions = []
    for a, b in itertools.combinations(modes, 2):
        diff = [(obj, sa, sb) for (obj, sa), (_, sb) in zip(a.states, b.states, strict=True)
                if sa != sb]
        if len(diff) == 1 and _is_event(*diff[0][1:]) and _taken_by(task, *diff[0]):
            transitions.append((a.index, b.index))
    start_cond = task.start.mode
    start = next((m.index for m in modes if all(
        (m.state(o) == s) if not isinstance(m.state(o), frozenset)
        else (m.state(o) == frozenset(s.split(GRASP_SET))) for o, s in start_cond.items())), -1)
    goal = [m.index for m in modes if m.matches(task.goal.mode)]
    return ModeGraph(modes, transitions, start, goal, names)
