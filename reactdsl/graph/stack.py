"""Per-mode constraint stacks: which constraints hold in which mode (paper eq. 1, 2).

Always: joint position and velocity limits, loop closures, extra constraints whose ``when``
selects the mode. Per object: its placement's constraints, or one grasp constraint per grasp
holding it. Every constraint is built once and shared by the modes that use it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .constraint import Constraint
from .extra import extra_constraints
from .grasp import grasp_constraints
from .limits import position_limits, velocity_limits
from .loop import loop_constraints
from .modes import ModeGraph
from .placement import placement_constraints
from .selector import selects
from .symbols import SymbolicWorld


@dataclass
class ConstraintLibrary:
    """Every constraint of a task, by name, and the names active in each mode."""

    constraints: dict[str, Constraint] = field(default_factory=dict)
    stacks: list[list[str]] = field(default_factory=list)
    goal_region: list[str] = field(default_factory=list)

    def add(self, cs: list[Constraint]) -> list[str]:
        for c in cs:
            if c.name in self.constraints and self.constraints[c.name] is not c:
                raise ValueError(f"two constraints are named '{c.name}'")
            self.constraints[c.name] = c
        return [c.name for c in cs]

    def of(self, mode: int, *, level: str | None = None, bounds: bool | None = None
           ) -> list[Constraint]:
        """Constraints of ``mode``, optionally of one level and with/without bound rows."""
        out = [self.constraints[n] for n in self.stacks[mode]]
        if level is not None:
            out = [c for c in out if c.level == level]
        if bounds is not None:
            out = [c for c in out if bool(c.bounds) == bounds]
        return out


def build_constraints(sw: SymbolicWorld, graph: ModeGraph) -> ConstraintLibrary:
    """Build every constraint once and the stack of each mode."""
    task = sw.world.task
    lib = ConstraintLibrary()
    always = lib.add([position_limits(sw), velocity_limits(sw)])
    for i, lp in enumerate(task.loops):
        always += lib.add(loop_constraints(sw, lp, i))
    extras = [(c, lib.add(extra_constraints(sw, c, c.name))) for c in task.constraints]
    objects = {o.name: o for o in task.objects}
    grasps = {g.label: g for g in task.grasps}
    states: dict[tuple[str, str], list[str]] = {}

    def state_rows(obj: str, state: str, is_grasp: bool) -> list[str]:
        key = (obj, state)
        if key not in states:
            cs = (grasp_constraints(sw, grasps[state]) if is_grasp
                  else placement_constraints(sw, objects[obj], state,
                                             objects[obj].placements[state]))
            states[key] = lib.add(cs)
        return states[key]

    for mode in graph.modes:
        names = list(always)
        for obj, s in mode.states:
            if isinstance(s, frozenset):
                for g in sorted(s):
                    names += state_rows(obj, g, True)
            else:
                names += state_rows(obj, s, False)
        for spec, cnames in extras:
            if selects(spec.when, mode):
                names += cnames
        lib.stacks.append(names)
    for i, body in enumerate(task.goal.region):
        lib.goal_region += lib.add(extra_constraints(sw, body, f"goal_region{i}"))
    return lib

