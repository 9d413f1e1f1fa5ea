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
from dataclasses import dataclass, field

import numpy as np

from ..compiler import CompiledTask
from ..control.collision import CollisionRows
from ..control.rows import ModeRows
from ..world.rest_pose import surface_rest
from .state import State

Distance = Callable[[np.ndarray, float, int], float]
"""(q, t, mode) -> the smallest distance (m) over the mode's body pairs."""


LIMIT_INSET = 0.01
"""Share of a coordinate's range that a projected limit violation is pulled inside by."""
SEED_AFTER = 20
"""Consecutive failed direct tries after which tries alternate with neighbour-seeded ones."""
NEIGHBOUR_TRIES = 20
"""Direct tries for the neighbour state of one neighbour-seeded try."""
REPEL_BAND = 0.01
"""b (m): repaired projections push pairs closer than margin + b/2 out to margin + b."""
REPEL_ITERS = 30
"""Gauss–Newton iterations of the repulsion stage (every one computes all pair distances)."""
"""b (m): repaired projections push pairs closer than margin + b/2 out to margin + b."""


@dataclass
class Sampled:
    states: list[State]
    tries: int
    seeded: int = 0
    """How many of ``states`` came from a neighbour mode's state."""

    @property
    def acceptance(self) -> float:
        return len(self.states) / max(1, self.tries)


KINDS = ("direct", "repaired", "neighbour")
"""Kinds of try: plain projection from ``_initial``; projection with collision repulsion
from ``_initial``; the same from a neighbour mode's valid state."""


@dataclass
class ModeStats:
    """Tries and accepted tries of one mode, per kind of try (``KINDS``)."""

    tries: dict[str, int] = field(default_factory=lambda: dict.fromkeys(KINDS, 0))
    accepted: dict[str, int] = field(default_factory=lambda: dict.fromkeys(KINDS, 0))

    def count(self, kind: str, ok: bool) -> None:
        self.tries[kind] += 1
        self.accepted[kind] += ok

    @property
    def acceptance(self) -> float:
        return sum(self.accepted.values()) / max(1, sum(self.tries.values()))

    def to_json(self) -> dict:
        return {"tries": sum(self.tries.values()), "accepted": sum(self.accepted.values()),
                "acceptance": self.acceptance,
                "by_kind": {k: {"tries": self.tries[k], "accepted": self.accepted[k],
                                "acceptance": self.accepted[k] / self.tries[k]
                                if self.tries[k] else None} for k in KINDS}}


class StateSampler:
    def __init__(self, compiled: CompiledTask, *, min_distance: Distance | None = None,
                 t: float = 0.0, collisions: CollisionRows | None = None):
        """``min_distance`` decides validity; ``collisions`` (distance rows of every
        checked pair, e.g. ``sim.safety.all_pairs``) lets repaired tries push bodies
        apart; without it they only project onto the rows and limits."""
        self.c = compiled
        self.collisions = collisions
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
        inset = LIMIT_INSET * (self.hi - self.lo)
        self._lo_in, self._hi_in = self.lo + inset, self.hi - inset
        self.seed_after = SEED_AFTER
        """Consecutive failed tries after which the tries are repaired (``sample``)."""
        self.stats: dict[int, ModeStats] = {}
        """Tries and acceptances per mode and source, over every ``sample`` call."""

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

    def project(self, mode: int, q: np.ndarray, *, iters: int = 100, tol: float = 1e-6,
                repel: bool = False) -> np.ndarray | None:
        """Damped Gauss–Newton (Levenberg–Marquardt, steps capped at 0.5) onto the mode's
        equality rows, its violated inequality rows and the violated limits; None if it does
        not converge.

        A coordinate outside its limits gets the row ``q_i − (hi_i − δ_i)`` (or
        ``(lo_i + δ_i) − q_i``), δ_i = ``LIMIT_INSET`` of its range: it is pulled just inside
        rather than onto the limit, so the state does not start pressed against it. With
        ``repel`` (and ``collisions`` given), every checked pair closer than margin + b/2
        (b = ``REPEL_BAND``) gets the row ``margin + b − d(q)`` with Jacobian ``−J_d``: bodies
        in contact or interpenetrating are pushed apart while the mode's rows hold."""
        fn = self.c.mode_function(mode)
        eq = self.rows.position[mode].equality
        zero = np.zeros(self.world.nq)
        eye = np.eye(len(q))
        repel = repel and self.collisions is not None
        for _ in range(iters):
            f, jac, *_ = fn.call_views(q, zero, self._t)
            f = f.ravel()
            active = eq | (f > 0)  # violated inequalities are pushed to their boundary
            r, j = f[active], jac[active]
            over, under = q > self.hi, q < self.lo
            if over.any() or under.any():
                r = np.concatenate((r, q[over] - self._hi_in[over], self._lo_in[under] - q[under]))
                j = np.vstack((j, eye[over], -eye[under]))
            if repel:
                d, jd = self.collisions.rows(q, zero, self.t, mode)[:2]
                close = d < self.margin + 0.5 * REPEL_BAND
                if close.any():
                    r = np.concatenate((r, self.margin + REPEL_BAND - d[close]))
                    j = np.vstack((j, -jd[close]))
            if r.size == 0 or np.abs(r).max() < tol:
                return q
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
        """Up to ``n`` valid states of ``mode`` (fewer if ``max_tries`` runs out).

        Each try projects one initial configuration and keeps it if ``valid``. The first tries
        are *direct*: from ``_initial`` (uniform robot configuration, objects at their
        placement), projected onto the mode's rows and limits. After ``seed_after``
        consecutive failures the remaining tries of the call become *repaired*: a projection
        that ends in collision is continued with colliding bodies pushed apart
        (``project(repel=True)``, when ``collisions`` is given), and every
        second one starts from a valid state of a random neighbour mode
        (``_from_neighbour``) instead of ``_initial``. That is what makes modes with many
        coupled rows (a two-hand handover through a window) sampleable; easy modes never
        leave the direct tries, so their samples are what plain rejection gives."""
        rng = np.random.default_rng(seed)
        states: list[State] = []
        tries = seeded = fails = 0
        hard = False
        limit = max_tries if max_tries is not None else 200 * n
        st = self.stats.setdefault(mode, ModeStats())
        neighbours = self.c.graph.neighbours(mode)
        while len(states) < n and tries < limit:
            tries += 1
            hard = hard or fails >= self.seed_after  # for the rest of this call
            from_neighbour = hard and bool(neighbours) and tries % 2 == 0
            q0 = self._from_neighbour(neighbours, rng) if from_neighbour else \
                self._initial(mode, rng)
            q = None if q0 is None else self.project(mode, q0)
            ok = q is not None and self.valid(mode, q)
            if hard and not ok and q is not None and self.collisions is not None:
                q = self.project(mode, q, iters=REPEL_ITERS, repel=True)
                ok = q is not None and self.valid(mode, q)
            st.count("neighbour" if from_neighbour else "repaired" if hard else "direct", ok)
            if ok:
                states.append(State(q, self.velocity(mode, q), self.t, mode))
                seeded += from_neighbour
                fails = 0
            else:
                fails += 1
        return Sampled(states, tries, seeded)

    def _from_neighbour(self, neighbours: list[int], rng: np.random.Generator
                        ) -> np.ndarray | None:
        """The configuration of a valid state of a random neighbour mode (direct tries only,
        at most ``NEIGHBOUR_TRIES``, so the search never recurses), or None."""
        other = int(neighbours[rng.integers(len(neighbours))])
        for _ in range(NEIGHBOUR_TRIES):
            q = self.project(other, self._initial(other, rng))
            if q is not None and self.valid(other, q):
                return q
        return None
