"""Valid random states of a mode: random configurations projected onto its constraints.

A sample starts from a uniformly random robot configuration inside the limits (continuous
joints in [−π, π]), objects at their placement (discrete value, or a random point of the
surface region at a random yaw) or at a random nearby pose when held. Gauss–Newton with
damped minimum-norm steps ``Δq = −Jᵀ(JJᵀ + λI)⁻¹ f`` projects it onto the mode's equality
rows (and the inequality rows it violates, held at their boundary); it is accepted
when the equalities hold (|f| ≤ 1e-6), the inequality rows hold, the limits hold and every
checked body pair of the mode keeps ``distance ≥ margin``. Velocities are the least-norm q̇
with the mode's equalities unchanging to first order, ``J q̇ + ∂f/∂t = 0`` and ``G q̇ + g₀ = 0``
(``velocity``): zero, unless a surface moves — a box resting on a belt or a turntable moves
with it (at zero velocity it slid 2 mm out of a 1 cm placement region while the no-slip row
caught up, and the protocol counted that against the controller).

``sample`` reports the acceptance rate, so a task whose modes are hard to sample shows it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..compiler import CompiledTask
from ..control.rows import ModeRows
from ..world.rest_pose import surface_rest
from .state import State

Distance = Callable[[np.ndarray, float, int], float]
"""(q, t, mode) -> the smallest distance (m) over the mode's body pairs."""


@dataclass
class Sampled:
    states: list[State]
    tries: int

    @property
    def acceptance(self) -> float:
        return len(self.states) / max(1, self.tries)


class StateSampler:
    def __init__(self, compiled: CompiledTask, *, min_distance: Distance | None = None,
                 t: float = 0.0):
        self.c = compiled
        self.world = compiled.world
        self.rows = ModeRows.from_library(compiled.constraints)
        self.min_distance = min_distance
        self.margin = compiled.task.collision.margin
        self.t = t
        coords = self.world.coordinates
        self.lo = np.array([c.lower if c.bounded else -math.pi for c in coords])
        self.hi = np.array([c.upper if c.bounded else math.pi for c in coords])
        self.robot = np.array([c.owner != "object" for c in coords])
        self._objects = {o.name: o for o in self.world.task.objects}
        self._t = np.array([t])

    def _initial(self, mode: int, rng: np.random.Generator) -> np.ndarray:
        q = self.world.neutral()
        q[self.robot] = rng.uniform(self.lo[self.robot], self.hi[self.robot])
        for obj, state in self.c.graph.modes[mode].states:
            o = self._objects[obj]
            idx = [i for i, c in enumerate(self.world.coordinates)
                   if c.owner == "object" and c.owner_name == obj]
            if isinstance(state, frozenset):
                q[idx] = rng.uniform(self.lo[idx], self.hi[idx]) if o.joint.dof == 1 else \
                    q[idx]
                continue
            pl = o.placements[state]
            if pl.kind == "q":
                q[idx] = pl.q
            elif pl.kind == "surface":
                q[idx] = self._on_surface(o, pl, rng)
        return q

    def _on_surface(self, o, pl, rng) -> np.ndarray:
        """Free-object coordinates resting at a random point of the surface region."""
        reg = pl.region
        x = rng.uniform(*reg.x) if reg.x else 0.0
        y = rng.uniform(*reg.y) if reg.y else 0.0
        yaw = rng.uniform(*reg.yaw) if reg.yaw else rng.uniform(-math.pi, math.pi)
        return surface_rest(self.world.frames, o, pl, x, y, yaw, self.t)

    def project(self, mode: int, q: np.ndarray, *, iters: int = 100, tol: float = 1e-6
                ) -> np.ndarray | None:
        """Damped Gauss–Newton (Levenberg–Marquardt, steps capped at 0.5) onto the mode's
        equality rows and its violated inequality rows; None if it does not converge."""
        fn = self.c.mode_function(mode)
        eq = self.rows.position[mode].equality
        zero = np.zeros(self.world.nq)
        for _ in range(iters):
            f, jac, *_ = fn.call_views(q, zero, self._t)
            f = f.ravel()
            active = eq | (f > 0)  # violated inequalities are pushed to their boundary
            r = f[active]
            if r.size == 0 or np.abs(r).max() < tol:
                return q
            j = jac[active]
            step = j.T @ np.linalg.solve(j @ j.T + 1e-6 * np.eye(len(r)), r)
            norm = np.abs(step).max()
            q = q - (step if norm <= 0.5 else step * (0.5 / norm))
            if not np.all(np.isfinite(q)):
                return None
        return None

    def velocity(self, mode: int, q: np.ndarray) -> np.ndarray:
        """The least-norm q̇ (rad/s, m/s) that keeps the equality rows of ``mode`` at rest:
        ``[J; G]_eq q̇ = −[∂f/∂t; g₀]_eq`` (f, g at q̇ = 0; g is linear in q̇)."""
        n = self.world.nq
        f, jac, fd, _fdd0, g, big_g, _gd0 = self.c.mode_function(mode).call_views(
            q, np.zeros(n), self._t)
        eq = np.concatenate((self.rows.position[mode].equality, self.rows.velocity[mode].equality))
        rows = np.concatenate((jac, big_g))[eq]
        rhs = -np.concatenate((fd.ravel(), g.ravel()))[eq]
        if not len(rows) or not np.any(rhs):
            return np.zeros(n)
        return np.linalg.lstsq(rows, rhs, rcond=None)[0]

    def valid(self, mode: int, q: np.ndarray, *, tol: float = 1e-6) -> bool:
        if np.any(q < self.lo - tol) or np.any(q > self.hi + tol):
            return False
        f = self.c.mode_function(mode).call_views(q, np.zeros(self.world.nq), self._t)[0]
        eq = self.rows.position[mode].equality
        f = f.ravel()
        if f.size and (np.abs(f[eq]).max(initial=0) > 1e-4 or f[~eq].max(initial=-1) > tol):
            return False
        if self.min_distance is not None and self.min_distance(q, self.t, mode) < self.margin:
            return False
        return True

    def sample(self, mode: int, n: int, *, seed: int = 0, max_tries: int | None = None
               ) -> Sampled:
        """Up to ``n`` valid states of ``mode`` (fewer if ``max_tries`` runs out)."""
        rng = np.random.default_rng(seed)
        states, tries = [], 0
        limit = max_tries if max_tries is not None else 200 * n
        while len(states) < n and tries < limit:
            tries += 1
            q = self.project(mode, self._initial(mode, rng))
            if q is not None and self.valid(mode, q):
                states.append(State(q, self.velocity(mode, q), self.t, mode))
        return Sampled(states, tries)
