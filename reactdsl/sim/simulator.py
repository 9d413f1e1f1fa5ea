"""The simulator: integrates q̈ from the controller at the task's rate and tracks the mode.

Integration is exact for the acceleration held over a step of Δt = 1/rate_hz (200 Hz by
default): q ← q + q̇ Δt + ½ q̈ Δt², q̇ ← q̇ + q̈ Δt, t ← t + Δt — the plain double integration
of the paper (no O(Δt²) drift of the constraints from the integrator itself). A non-finite q̈ is
never integrated (the controller cannot return one; this guards the invariant). With a
mode target, after each step the tracked mode switches to the target once its constraints
hold (``tracking.holds``), or if the target mode is not a neighbour of the current one in
the graph, never (a jump is not a physical event).

Where the controller's native core is available (``control/native_core.py``, the default)
the steps run in C, one call per decision (``advance``; ``step`` is one step of it), with the
same integration, tracking and counters; the Python controller runs otherwise
(``REACTDSL_NATIVE=0``, or ``native=False``).

Disturbances: ``drop(object, placement)`` puts an object back to a rest state and switches
the tracked mode accordingly (a part slips out of the gripper); ``set_state`` sets q, q̇ or
t directly; ``add_obstacle`` makes an obstacle appear (``obstacles.py``): from the next step
on, every controller keeps clear of it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..compiler import CompiledTask
from ..control.controller import Controller, StepResult
from ..control.native_core import STATUS, NativeCore
from ..control.targets import ModeTarget, Target
from . import arguments
from .state import State
from .tracking import holds


class GoalTest(Protocol):
    """The task's goal set (``env.goal.GoalSet``): its goal modes and the test of a state."""

    modes: frozenset[int]

    def reached(self, state: State) -> bool: ...


@dataclass
class Advance:
    """What ``Simulator.advance`` did: steps run, whether the goal holds at the end, the
    smallest collision distance the controller saw (m, inf when no pair was active)."""

    steps: int
    reached: bool
    min_distance: float


@dataclass
class Events:
    """Counters of what happened during simulation."""

    steps: int = 0
    switches: list[tuple[float, int, int]] = field(default_factory=list)
    braked: int = 0
    relaxed: int = 0
    clipped: int = 0
    qp_iterations: int = 0
    """DAQP iterations of the main QPs (native core only)."""


class Simulator:
    def __init__(self, compiled: CompiledTask, controller: Controller, state: State, *,
                 native: bool = True):
        self.compiled = compiled
        self.use_native = native
        self.controller = controller
        self.state = state
        self.dt = 1.0 / compiled.task.controller.rate_hz
        self.tol = compiled.task.controller.tolerance
        self.events = Events()
        graph = compiled.graph
        self._neighbours = {m.index: set(graph.neighbours(m.index)) for m in graph.modes}
        self.last: StepResult | None = None
        self.world = compiled.world
        """The world the controller avoids: the task's, plus obstacles added at run time."""

    def add_obstacle(self, description) -> None:
        """An obstacle appears (task-file syntax, see ``obstacles.parse_obstacle``)."""
        from .obstacles import add_to_controller, parse_obstacle, with_obstacle

        self.world = with_obstacle(self.world, parse_obstacle(description))
        add_to_controller(self.controller, self.world)

    def mode_holds(self, mode: int, state: State | None = None) -> bool:
        s = state or self.state
        out = self.controller.evaluate(mode, s.q, s.qd, s.t)
        rows = self.controller.rows
        return holds(out, rows.position[mode].equality, rows.velocity[mode].equality, self.tol)

    @property
    def native(self) -> NativeCore | None:
        """The controller's native core when this simulator uses it (else None)."""
        return self.controller.native_core() if self.use_native else None

    def step(self, target: Target) -> StepResult:
        """One control step towards ``target``."""
        core = self.native
        if core is not None:
            mode = self.state.mode
            ev = core.simulate(self.state, target, 1)
            self._count(ev, mode)
            self.last = StepResult(core.last_qdd(), STATUS[ev.status], "native",
                                   ev.hard_rows, ev.target_rows, ev.collision_rows,
                                   ev.last_min_distance)
            return self.last
        return self._step_python(target)

    def _count(self, ev, mode: int) -> None:
        e = self.events
        e.steps += ev.steps
        e.braked += ev.braked
        e.relaxed += ev.relaxed
        e.clipped += ev.clipped
        e.qp_iterations += ev.qp_iterations
        if ev.switched:
            e.switches.append((self.state.t, mode, self.state.mode))

    def advance(self, target: Target, steps: int, goal: GoalTest | None = None,
                record: list | None = None) -> Advance:
        """Up to ``steps`` control steps of ``target``, stopping early once ``goal`` holds
        (checked before the first step and after each, as ``TaskEnv.step`` counts a
        decision); ``record`` gets (t, q, q̇, mode) after every step. Native: one C call
        per stretch between mode switches (a plain list ``record`` is filled afterwards);
        Python, or a ``record`` whose ``append`` calls back: ``step`` in a loop."""
        core = self.native
        s = self.state
        if core is None or (record is not None and type(record) is not list):
            # step by step: the Python controller, or a recorder whose append calls back
            # (``learn/step_tap.py``: probes that read or disturb the simulator between steps)
            min_d = np.inf
            reached = goal is not None and goal.reached(s)
            done = 0
            while done < steps and not reached:
                res = self.step(target)
                done += 1
                min_d = min(min_d, res.min_distance)
                s = self.state
                if record is not None:
                    record.append((s.t, s.q.copy(), s.qd.copy(), s.mode))
                reached = goal is not None and goal.reached(self.state)
            return Advance(done, reached, min_d)
        done, min_d, reached = 0, np.inf, False
        n = len(s.q)
        while True:
            check = goal is not None and s.mode in goal.modes
            left = steps - done
            buf = np.empty((left, 2 + 2 * n)) if record is not None and left else None
            mode = s.mode
            ev = core.simulate(s, target, left, check_goal=check, record=buf)
            self._count(ev, mode)
            if buf is not None:
                for row in buf[:ev.steps]:
                    record.append((float(row[0]), row[2:2 + n].copy(), row[2 + n:].copy(),
                                   int(row[1])))
            done += ev.steps
            min_d = min(min_d, ev.min_distance)
            if ev.steps:
                self.last = StepResult(core.last_qdd(), STATUS[ev.status], "native",
                                       ev.hard_rows, ev.target_rows, ev.collision_rows,
                                       ev.last_min_distance)
            reached = bool(ev.reached)
            if reached or not ev.switched:
                break
            if done >= steps:
                reached = goal is not None and goal.reached(s)
                break
        return Advance(done, reached, min_d)

    def _step_python(self, target: Target) -> StepResult:
        """One control step with the Python controller."""
        s = self.state
        res = self.controller.step(s.mode, target, s.q, s.qd, s.t)
        qdd = res.qdd if np.all(np.isfinite(res.qdd)) else np.zeros_like(s.qd)
        s.q = s.q + s.qd * self.dt + (0.5 * self.dt**2) * qdd
        s.qd = s.qd + qdd * self.dt
        s.t += self.dt
        self.events.steps += 1
        self.events.braked += res.status == "braked"
        self.events.relaxed += res.status == "relaxed"
        self.events.clipped += res.status == "clipped"
        if (isinstance(target, ModeTarget) and target.mode != s.mode
                and target.mode in self._neighbours[s.mode] and self.mode_holds(target.mode)):
            self.events.switches.append((s.t, s.mode, target.mode))
            s.mode = target.mode
        self.last = res
        return res

    def run(self, target: Target, duration: float) -> State:
        """Run ``target`` for ``duration`` seconds (rounded to whole steps)."""
        self.advance(target, max(1, round(duration / self.dt)))
        return self.state

    def drop(self, obj: str, placement: str, q_object: np.ndarray | None = None) -> None:
        """Disturbance: ``obj`` is suddenly at rest in ``placement`` (its coordinates set to
        the placement's discrete value, or to ``q_object``) and the tracked mode follows."""
        world = self.compiled.world
        spec = arguments.object_name(self.compiled, obj)
        placement = arguments.placement(spec, placement)
        idx = [i for i, c in enumerate(world.coordinates) if c.owner_name == obj
               and c.owner == "object"]
        pl = spec.placements[placement]
        if q_object is None:
            if pl.kind != "q":
                raise arguments.ArgumentError(f"placement '{placement}' is not discrete: "
                                              f"give q_object")
            q_object = np.asarray(pl.q, dtype=float)
        q_object = arguments.vector("q_object", q_object, len(idx))
        self.state.q[idx] = q_object
        self.state.qd[idx] = 0.0
        states = dict(self.compiled.graph.modes[self.state.mode].states)
        states[obj] = placement
        match = [m.index for m in self.compiled.graph.modes if dict(m.states) == states]
        if not match:
            raise ValueError(f"no mode has {obj}={placement} with the other objects as now")
        self.state.mode = match[0]

    def set_state(self, q: np.ndarray | None = None, qd: np.ndarray | None = None,
                  t: float | None = None) -> None:
        nq = self.compiled.world.nq  # all checked before anything is set
        q = None if q is None else arguments.vector("q", q, nq)
        qd = None if qd is None else arguments.vector("qd", qd, nq)
        t = None if t is None else arguments.scalar("t", t, minimum=0.0)
        if q is not None:
            self.state.q = q
        if qd is not None:
            self.state.qd = qd
        if t is not None:
            self.state.t = t
