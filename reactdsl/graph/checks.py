"""Compile-time checks of the graph: problems no schema can see.

Each raises ``CompileError`` with a message that names the task part at fault:
the start mode breaks the rules; no goal mode exists or none is reachable from the start; an
extra constraint's ``when`` selects no mode; a loop closure cannot be closed near the start
configuration (Gauss–Newton on the closures from the nominal start).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from ..errors import ReactdslError
from ..spec.errors import PathT, Problem, dotted
from ..spec.task import TaskSpec
from ..world.rest_pose import region_centre, surface_rest
from .modes import ModeGraph
from .selector import selects
from .stack import ConstraintLibrary
from .symbols import SymbolicWorld


class CompileError(ReactdslError):
    """The task is valid YAML and schema but cannot be compiled; the message says why."""

    def __init__(self, message: str, path: PathT = ()):
        super().__init__(message)
        self.message = message
        self.path = path
        """Field path of the construct at fault, as in ``SpecError`` problems."""
        self.problem: Problem | None = None
        """Set by ``locate``: the same message with the construct's file:line:col."""

    def locate(self, task: TaskSpec) -> CompileError:
        """Attach the file position of ``path`` (when the task was loaded from a file)."""
        where = task.locate(self.path)
        if where is not None and self.problem is None:
            self.problem = Problem(*where, dotted(self.path), self.message)
        return self

    def format(self, file: object, *, warning: bool = False) -> str:
        """One line: ``file:line:col: field: message`` once located, else ``file: error: …``;
        as a warning ``file:line:col: warning: field: message``."""
        p = self.problem
        if p is None:
            return f"{file}: {'warning' if warning else 'error'}: {self}"
        if not warning:
            return str(self)
        return Problem(p.file, p.line, p.column, "", f"warning: {dotted(self.path)}: "
                       f"{self.message}").format()

    def __str__(self) -> str:
        if self.problem is not None:
            return self.problem.format()
        return f"{dotted(self.path)}: {self.message}" if self.path else self.message


def check_graph(graph: ModeGraph) -> None:
    if graph.start < 0:
        raise CompileError("the start mode breaks the rules (a gripper holds two objects, or "
                           "more than rules.max_held objects are held)", ("start", "mode"))
    if not graph.goal:
        raise CompileError("no mode satisfies the goal condition under the rules",
                           ("goal", "mode"))
    dist = graph.distances_from(graph.start)
    if not any(g in dist for g in graph.goal):
        start = graph.modes[graph.start].label
        raise CompileError(f"no goal mode is reachable from the start mode ({start}) through "
                           "pick, place and handover transitions; add grasps or placements "
                           "that connect them", ("goal",))


def check_selectors(sw: SymbolicWorld, graph: ModeGraph) -> None:
    for i, c in enumerate(sw.world.task.constraints):
        if not any(selects(c.when, m) for m in graph.modes):
            raise CompileError(f"constraint '{c.name}' selects no mode of the graph; check its "
                               "holding/not_holding/mode conditions", ("constraints", i, "when"))


def nominal_start(sw: SymbolicWorld) -> np.ndarray:
    """Neutral configuration with the start placements applied — a discrete value, or the
    middle of a surface region — and then ``start.q``, which wins. Objects resting on other
    objects are placed after their support, on its pose at that configuration."""
    world = sw.world
    q = world.neutral()
    objects = {o.name: o for o in world.task.objects}
    on_objects = []
    for obj, state in world.task.start.mode.items():
        pl = objects[obj].placements.get(state)
        if pl is not None and pl.kind == "q":
            q[world.index(obj)] = pl.q[0]
        elif pl is not None and pl.kind == "surface":
            if pl.surface.split("/", 1)[0] in objects:
                on_objects.append((obj, pl))
                continue
            i = world.index(f"{obj}/x")
            q[i:i + 6] = surface_rest(world.frames, objects[obj], pl, *region_centre(pl))
    for name, value in world.task.start.q.items():
        q[world.index(name)] = value
    placed: set[str] = set()
    for _ in range(len(on_objects)):  # supports first: at most one pass per level of a stack
        for obj, pl in on_objects:
            support = pl.surface.split("/", 1)[0]
            if obj in placed or any(support == o and o not in placed for o, _ in on_objects):
                continue
            data = world.model.createData()
            pin.framesForwardKinematics(world.model, data, q)
            m = data.oMf[world.frame_id(pl.surface)]
            i = world.index(f"{obj}/x")
            q[i:i + 6] = surface_rest(world.frames, objects[obj], pl, *region_centre(pl),
                                      surface_pose=(m.translation, m.rotation))
            placed.add(obj)
    for name, value in world.task.start.q.items():
        q[world.index(name)] = value
    return q


def _loop_path(sw: SymbolicWorld, name: str) -> PathT:
    """Field path of the loop whose closure constraint is called ``name``."""
    for i, lp in enumerate(sw.world.task.loops):
        if name in (lp.name or f"loop{i}", f"{lp.name or f'loop{i}'}/not_flipped"):
            return ("loops", i)
    return ("loops",)


def check_loops(sw: SymbolicWorld, lib: ConstraintLibrary, *, tol: float = 1e-6) -> np.ndarray:
    """Close every loop from the nominal start; return the closed configuration.

    Gauss–Newton on the equality rows only: a ``frame`` loop's ``not_flipped`` row is the
    inequality −cos θ ≤ 0 (about −1 when closed) that picks the branch, not a residual; it is
    checked once the equalities hold."""
    q0 = nominal_start(sw)
    loops = [c for c in lib.constraints.values() if c.source == "loop"]
    equal = [c for c in loops if c.equality]
    if not equal:
        return q0
    f = ca.vertcat(*[c.expr for c in equal])
    fn = ca.Function("loops", [sw.q], [f, ca.jacobian(f, sw.q)])
    q = q0.copy()
    for _ in range(100):
        r, jac = (np.asarray(x) for x in fn(q))
        r = r.ravel()
        if np.abs(r).max() < tol:
            break
        # minimum-norm Gauss–Newton step: stays near the start where the chain is redundant
        q = q - np.linalg.lstsq(jac, r, rcond=None)[0]
    else:
        worst = max(equal, key=lambda c: _value(sw, c, q))
        raise CompileError(f"closure '{worst.name}' cannot be closed near the start "
                           f"configuration (residual {np.abs(r).max():.3g} m or rad after 100 "
                           "Gauss–Newton steps); check the loop's frames and the start joint "
                           "values", _loop_path(sw, worst.name))
    for c in loops:
        if not c.equality and _value(sw, c, q) > tol:
            raise CompileError(f"closure '{c.name.removesuffix('/not_flipped')}' closes only "
                               "with the frames turned by more than 90° against each other "
                               "near the start; check the loop frames' orientations",
                               _loop_path(sw, c.name))
    return q


def _value(sw: SymbolicWorld, c, q: np.ndarray) -> float:
    """Largest entry of |row| for equalities, largest row value for inequalities."""
    v = np.asarray(ca.Function("v", [sw.q], [c.expr])(q)).ravel()
    return float(np.abs(v).max() if c.equality else v.max())
