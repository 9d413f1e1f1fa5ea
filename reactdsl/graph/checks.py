"""Compile-time checks of the graph: problems no schema can see.

Each raises ``CompileError`` with a message that names the task part at fault:
the start mode breaks the rules; no goal mode exists or none is reachable from the start; an
extra constraint's ``when`` selects no mode; a loop closure cannot be closed near the start
configuration (Gauss–Newton on the closures from the nominal start).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import ReactdslError
from ..world.rest_pose import region_centre, surface_rest
from .modes import ModeGraph
from .selector import selects
from .stack import ConstraintLibrary
from .symbols import SymbolicWorld


class CompileError(ReactdslError):
    """The task is valid YAML and schema but cannot be compiled; the message says why."""


def check_graph(graph: ModeGraph) -> None:
    if graph.start < 0:
        raise CompileError("start.mode: the start mode breaks the rules (a gripper holds two "
                           "objects, or more than rules.max_held objects are held)")
    if not graph.goal:
        raise CompileError("goal.mode: no mode satisfies the goal condition under the rules")
    dist = graph.distances_from(graph.start)
    if not any(g in dist for g in graph.goal):
        start = graph.modes[graph.start].label
        raise CompileError(f"goal: no goal mode is reachable from the start mode ({start}) "
                           "through pick, place and handover transitions; add grasps or "
                           "placements that connect them")


def check_selectors(sw: SymbolicWorld, graph: ModeGraph) -> None:
    for i, c in enumerate(sw.world.task.constraints):
        if not any(selects(c.when, m) for m in graph.modes):
            raise CompileError(f"constraints[{i}].when: constraint '{c.name}' selects no mode "
                               "of the graph; check its holding/not_holding/mode conditions")


def nominal_start(sw: SymbolicWorld) -> np.ndarray:
    """Neutral configuration with the start placements applied — a discrete value, or the
    middle of a surface region — and then ``start.q``, which wins."""
    world = sw.world
    q = world.neutral()
    objects = {o.name: o for o in world.task.objects}
    for obj, state in world.task.start.mode.items():
        pl = objects[obj].placements.get(state)
        if pl is not None and pl.kind == "q":
            q[world.index(obj)] = pl.q[0]
        elif pl is not None and pl.kind == "surface":
            i = world.index(f"{obj}/x")
            q[i:i + 6] = surface_rest(world.frames, objects[obj], pl, *region_centre(pl))
    for name, value in world.task.start.q.items():
        q[world.index(name)] = value
    return q


def check_loops(sw: SymbolicWorld, lib: ConstraintLibrary, *, tol: float = 1e-6) -> np.ndarray:
    """Close every loop from the nominal start; return the closed configuration."""
    q0 = nominal_start(sw)
    loops = [c for c in lib.constraints.values() if c.source == "loop"]
    if not loops:
        return q0
    f = ca.vertcat(*[c.expr for c in loops])
    fn = ca.Function("loops", [sw.q], [f, ca.jacobian(f, sw.q)])
    q = q0.copy()
    for _ in range(100):
        r, jac = (np.asarray(x) for x in fn(q))
        r = r.ravel()
        if np.abs(r).max() < tol:
            return q
        # minimum-norm Gauss–Newton step: stays near the start where the chain is redundant
        q = q - np.linalg.lstsq(jac, r, rcond=None)[0]
    worst = max(loops, key=lambda c: float(np.abs(np.asarray(ca.Function(
        "w", [sw.q], [c.expr])(q))).max()))
    raise CompileError(f"loops: closure '{worst.name}' cannot be closed near the start "
                       f"configuration (residual {np.abs(r).max():.3g} m after 100 Gauss–Newton "
                       "steps); check the loop's frames and the start joint values")
