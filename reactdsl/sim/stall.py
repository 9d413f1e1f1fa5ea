"""What blocks a stalled controller, by name.

A controller *stalls* when the robot has (nearly) stopped, ``max |q̇| ≤ speed`` (rad/s or
m/s), while its target is not reached: for a mode-switch controller k_σ' some row of σ' that
the current mode σ lacks has ``|f| >`` the task's position tolerance (equalities) or ``f > tol``
(inequalities, f ≤ 0 wanted); for a random-target controller k_q' the robot coordinates are
away from q'. The QP then trades the soft target rows against hard rows that are at their
bound, and those are what ``diagnose`` names, evaluated at the stalled state outside the
controller (the same compiled functions and collision geometry the controller uses):

- **collision pairs** of σ whose distance is within ``near`` (m) of the margin,
  ``d − margin ≤ near``: the braking barrier holds them at ``d ≥ margin``. Distances are those
  of the controller's own shapes (the links' fitted capsules, which contain the links), so a
  pair the controller keeps at the margin reads ``d ≈ margin`` here;
- **joint limits**: coordinates within ``near_limit`` (rad or m) of a position limit;
- **hard rows** of σ: position-level inequality rows (``f ≤ 0``: joint ranges, placement
  regions, pointing cones …) with ``f ≥ −near_limit``, i.e. at their boundary. Equality rows
  of σ (a grasp, a placement) are always held and are not listed.

Nothing here changes the controller; ``run`` calls it after an episode that ended with the
robot at rest short of its goal (``stalled_since`` finds when the rest began).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..compiler import CompiledTask
from ..control.collision import CollisionRows
from ..control.rows import ModeRows
from ..control.targets import ConfigTarget, ModeTarget, Target, config_error
from .state import State

SPEED = 1e-3
"""rad/s or m/s: the robot counts as at rest when every |q̇| is below this."""
NEAR = 5e-3
"""m: a pair blocks when its distance is within this of the collision margin."""
NEAR_LIMIT = 1e-2
"""rad or m: a coordinate blocks when within this of a position limit; a hard row when
f ≥ −this."""


@dataclass(frozen=True)
class Blocker:
    """One hard row at its bound. ``kind``: 'collision', 'joint limit' or 'constraint'."""

    kind: str
    name: str
    """'arm/wrist_3_link x wall' (bodies as in the task), 'arm/elbow_joint', or the
    constraint's name."""
    value: float
    """Distance (m), coordinate (rad or m) or row value f (≤ 0 wanted)."""
    bound: float
    """The margin (m), the limit (rad or m) or 0."""
    side: str = ""
    """For a joint limit: 'lower' or 'upper'."""

    def describe(self) -> str:
        if self.kind == "collision":
            return (f"collision {self.name} at {self.value:.4f} m (margin "
                    f"{self.bound:.3f} m)")
        if self.kind == "joint limit":
            return (f"joint limit {self.name} = {self.value:.4f} at its {self.side} limit "
                    f"{self.bound:.4f}")
        return f"constraint {self.name} at its bound (f = {self.value:.2e})"

    def to_json(self) -> dict:
        out = {"kind": self.kind, "name": self.name, "value": self.value, "bound": self.bound}
        return out | {"side": self.side} if self.side else out


@dataclass
class Stall:
    """The state of a controller at rest short of its target, and what holds it there."""

    t: float
    """Simulated time of the diagnosed state (s)."""
    mode: str
    target: str
    """The controller: 'to <mode label>' or "to q'" (a configuration)."""
    speed: float
    """max |q̇| (rad/s or m/s)."""
    residual: float
    """Largest unmet target row |f| (m or rad; inequalities f⁺), or max |q − q'|."""
    unmet: list[str]
    """Target constraints not met (for a configuration target: the coordinates)."""
    blockers: list[Blocker] = field(default_factory=list)
    since: float | None = None
    """Start of the rest that ends at ``t`` (s), when known."""

    @property
    def stalled(self) -> bool:
        """At rest with the target unmet."""
        return self.speed <= SPEED and bool(self.unmet)

    def describe(self) -> str:
        when = f"since t = {self.since:.1f} s" if self.since is not None else \
            f"at t = {self.t:.1f} s"
        head = (f"stalled {when} in {self.mode}: controller {self.target} at rest "
                f"(max |q̇| {self.speed:.1e}), target residual {self.residual:.3g} "
                f"({', '.join(self.unmet)})")
        if not self.blockers:
            return head + "; no collision pair, joint limit or hard row at its bound"
        return head + "; blocked by " + "; ".join(b.describe() for b in self.blockers)

    def to_json(self) -> dict:
        return {"t": self.t, "since": self.since, "mode": self.mode, "target": self.target,
                "speed": self.speed, "residual": self.residual, "unmet": self.unmet,
                "blockers": [b.to_json() for b in self.blockers]}


class StallDiagnosis:
    """Evaluates the rows of a task at a state; build once per task (the collision model
    costs some milliseconds), call ``diagnose`` per state."""

    def __init__(self, compiled: CompiledTask, *, near: float = NEAR,
                 near_limit: float = NEAR_LIMIT):
        self.compiled = compiled
        self.near = near
        self.near_limit = near_limit
        spec = compiled.task.collision
        self.margin = spec.margin
        # the controller's shapes, every pair of the mode whatever its distance
        self.collisions = CollisionRows(compiled.world, compiled.collisions, compiled.graph,
                                        spec.margin, 1e9)
        self.rows = ModeRows.from_library(compiled.constraints)
        self.tol = compiled.task.controller.tolerance.position
        self.robot = np.array([c.owner != "object" for c in compiled.world.coordinates])
        self.wrap = np.array([c.wraps for c in compiled.world.coordinates])

    def _eval(self, mode: int, state: State) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f, J of the position rows, null-space basis N of the mode's equality rows)."""
        fn = self.compiled.mode_function(mode)
        out = fn.call_views(state.q, state.qd, np.array([state.t], dtype=float))
        f, jac, big_g = (np.array(out[k], dtype=float) for k in (0, 1, 5))
        f = f.ravel()
        eq = np.concatenate((jac[self.rows.position[mode].equality],
                             big_g[self.rows.velocity[mode].equality]))
        nq = self.compiled.world.nq
        if not len(eq):
            return f, jac, np.eye(nq)
        _, sv, vt = np.linalg.svd(eq)
        rank = int((sv > 1e-9 * max(1.0, sv.max(initial=0.0))).sum())
        return f, jac, vt[rank:].T

    def _f(self, mode: int, state: State) -> np.ndarray:
        return self._eval(mode, state)[0]

    def target_residual(self, state: State, target: Target) -> tuple[float, list[str]]:
        """(largest unmet residual, names of the unmet target constraints or coordinates)."""
        if isinstance(target, ConfigTarget):
            err = np.where(self.robot, np.abs(config_error(state.q, target.q, self.wrap)),
                           0.0)
            coords = self.compiled.world.coordinates
            names = [coords[i].name for i in np.flatnonzero(err > self.tol)]
            return float(err.max(initial=0.0)), names
        assert isinstance(target, ModeTarget)
        f = self._f(target.mode, state)
        lay = self.rows.position[target.mode]
        rows, _ = self.rows.target_rows(state.mode, target.mode)
        res = np.where(lay.equality[rows], np.abs(f[rows]), np.maximum(f[rows], 0.0))
        unmet = sorted({lay.names[r] for r, e in zip(rows, res, strict=True) if e > self.tol})
        return float(res.max(initial=0.0)), unmet

    def blockers(self, state: State) -> list[Blocker]:
        """Collision pairs near the margin (closest first), joint limits, hard rows at their
        bound, of the state's mode."""
        out: list[Blocker] = []
        f, jac, null = self._eval(state.mode, state)

        def movable(row: np.ndarray) -> bool:
            # a row the mode's equalities keep constant (a placed object against a fixed
            # obstacle) cannot be what stops the motion
            return bool(np.linalg.norm(row @ null) > 1e-6 * max(1.0, np.linalg.norm(row)))

        d, jd = self.collisions.rows(state.q, np.zeros_like(state.q), state.t, state.mode)[:2]
        owner = self.compiled.world.geometry_owner
        worst: dict[tuple[str, str], float] = {}
        for (ga, gb), dk, jk in zip(self.collisions.row_names(), d, jd, strict=True):
            if dk - self.margin <= self.near and movable(jk):
                pair = tuple(sorted((owner.get(ga, ga), owner.get(gb, gb))))
                worst[pair] = min(worst.get(pair, np.inf), float(dk))
        out += [Blocker("collision", f"{a} x {b}", dk, self.margin)
                for (a, b), dk in sorted(worst.items(), key=lambda kv: kv[1])]
        eye = np.eye(len(state.q))
        for c, q, e in zip(self.compiled.world.coordinates, state.q, eye, strict=True):
            if not c.bounded or not movable(e):
                continue
            if q >= c.upper - self.near_limit:
                out.append(Blocker("joint limit", c.name, float(q), c.upper, "upper"))
            elif q <= c.lower + self.near_limit:
                out.append(Blocker("joint limit", c.name, float(q), c.lower, "lower"))
        lay = self.rows.position[state.mode]
        active: dict[str, float] = {}
        for name, eq, fk, jk in zip(lay.names, lay.equality, f, jac, strict=True):
            if not eq and fk >= -self.near_limit and movable(jk):
                active[name] = max(active.get(name, -np.inf), float(fk))
        out += [Blocker("constraint", n, v, 0.0) for n, v in active.items()]
        return out

    def diagnose(self, state: State, target: Target, label: str, *,
                 since: float | None = None) -> Stall:
        """The stall report of ``state`` under the controller towards ``target`` (``label``:
        how to name it, e.g. ``ActionSet.label``)."""
        residual, unmet = self.target_residual(state, target)
        return Stall(float(state.t), self.compiled.graph.modes[state.mode].label, label,
                     float(np.abs(state.qd).max(initial=0.0)), residual, unmet,
                     self.blockers(state), since)


def stalled_since(t: np.ndarray, qd: np.ndarray, speed: float = SPEED) -> float | None:
    """Start of the rest (every ``|q̇| ≤ speed``) that lasts to the end of a trajectory (t (n,),
    q̇ (n, nq)); None when it ends in motion."""
    moving = np.abs(qd).max(axis=1) > speed
    if not len(t) or moving[-1]:
        return None
    last = np.flatnonzero(moving)
    return float(t[last[-1] + 1] if len(last) else t[0])


def episode_stall(compiled: CompiledTask, state: State, target: Target, label: str,
                  t: np.ndarray | None = None, qd: np.ndarray | None = None) -> Stall | None:
    """The stall at the end of an episode that missed its goal, or None when the robot was
    still moving or the last controller's target was met. ``t``, ``qd``: the recorded
    trajectory, to date the start of the rest."""
    since = stalled_since(t, qd) if t is not None and qd is not None else None
    stall = StallDiagnosis(compiled).diagnose(state, target, label, since=since)
    return stall if stall.stalled else None
