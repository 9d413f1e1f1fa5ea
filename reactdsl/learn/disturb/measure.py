"""What every disturbed (and undisturbed) episode is judged by, measured at every control step.

- clearance: the smallest signed distance (m) over the body pairs the tracked mode checks,
  on the true shapes (links' convex hulls, objects' and obstacles' primitives; the
  controllers keep clear of fatter fitted capsules), obstacles added at run time included.
  A penetration is a step with clearance < 0;
- contact depth: the deepest overlap (m, ≥ 0) of the true shapes of the pairs the tracked
  mode leaves unchecked because they touch or are about to (``CollisionPlan.pairs``: a held
  object and its fingers, a held object and its placements' supports, a free gripper and
  what it can grasp). Touching is ~0; a held part carried through a table is centimetres.
  An episode counts as passing through when it exceeds ``CONTACT_DEPTH_TOL``;
- violation: the largest violation of the tracked mode's hard position rows (|f| of
  equalities, f⁺ of inequalities; m or rad), ``sim.safety.violation``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...control.collision import CollisionRows
from ...graph.collision_pairs import CollisionPlan, collision_plan
from ...sim.safety import violation

if TYPE_CHECKING:
    from ...env.task_env import TaskEnv
    from ...graph.modes import Mode
    from ...world.assemble import World

CONTACT_DEPTH_TOL = 0.002
"""m: an unchecked (touching) pair overlapping deeper than this on the true shapes is a body
passing through another, not a contact (fingers on a part, a part set down: below 1 mm)."""


class ExemptPairs(CollisionPlan):
    """The pairs a mode leaves unchecked: ``base`` less ``CollisionPlan.pairs``."""

    def __init__(self, plan: CollisionPlan):
        super().__init__(plan.bodies, plan.base)
        self._plan = plan

    def pairs(self, world: World, mode: Mode) -> list[tuple[str, str]]:
        return sorted(self.base - set(self._plan.pairs(world, mode)))


def true_shape_checker(env: TaskEnv) -> CollisionRows:
    """Distances of every pair the modes check in ``env.world``, on the true shapes."""
    w = env.world
    spec = env.compiled.task.collision
    return CollisionRows(w, collision_plan(w), env.compiled.graph, spec.margin, 1e9,
                         link_shapes="hull", touching=False)


def exempt_checker(env: TaskEnv) -> CollisionRows:
    """Distances of the pairs each mode leaves unchecked, on the true shapes."""
    w = env.world
    spec = env.compiled.task.collision
    return CollisionRows(w, ExemptPairs(collision_plan(w)), env.compiled.graph, spec.margin,
                         1e9, link_shapes="hull", touching=False)


class Measure:
    name = "measure"

    def __init__(self, series: bool = False):
        self.series = series
        self._world = None
        self._checker: CollisionRows | None = None
        self._exempt: CollisionRows | None = None
        self._cache: dict[int, tuple[CollisionRows, CollisionRows]] = {}

    def start(self, env: TaskEnv) -> None:
        self.min_d = np.inf
        self.closest = ""
        self.max_violation = 0.0
        self.penetration_steps = 0
        self.max_depth = 0.0
        self.below_margin_steps = 0
        self.contact_depth = 0.0
        self.contact_pair = ""
        self.contact_steps = 0
        self.steps = 0
        self.d_series: list[float] = []
        self._check(env)

    def _check(self, env: TaskEnv) -> float:
        if env.world is not self._world:  # an obstacle appeared: its pairs are checked too
            self._world = env.world
            pair = self._cache.get(id(env.world)) or (true_shape_checker(env),
                                                      exempt_checker(env))
            self._checker, self._exempt = pair
            self._cache = {id(env.world): pair}
        s = env.state
        self._touch(env)
        d = self._checker.rows(s.q, s.qd, s.t, s.mode)[0]
        if not len(d):
            return np.inf
        k = int(np.argmin(d))
        if d[k] < self.min_d:
            names = self._checker.row_names()
            self.closest = " – ".join(names[k]) if k < len(names) else ""
        return float(d[k])

    def _touch(self, env: TaskEnv) -> None:
        s = env.state
        d = self._exempt.rows(s.q, s.qd, s.t, s.mode)[0]
        if not len(d):
            return
        k = int(np.argmin(d))
        if d[k] < -CONTACT_DEPTH_TOL:
            self.contact_steps += 1
        if -d[k] > self.contact_depth:
            self.contact_depth = float(-d[k])
            names = self._exempt.row_names()
            self.contact_pair = " – ".join(names[k]) if k < len(names) else ""

    def after_step(self, env: TaskEnv) -> None:
        d = self._check(env)
        margin = env.compiled.task.collision.margin
        self.steps += 1
        self.min_d = min(self.min_d, d)
        if d < 0:
            self.penetration_steps += 1
            self.max_depth = max(self.max_depth, -d)
        if d < margin - 1e-9:
            self.below_margin_steps += 1
        self.max_violation = max(self.max_violation, violation(env.sim)[0])
        if self.series:
            self.d_series.append(d)

    def report(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "min_clearance_m": float(self.min_d), "closest_pair": self.closest,
            "penetration_steps": self.penetration_steps, "max_penetration_m": self.max_depth,
            "below_margin_steps": self.below_margin_steps,
            "max_violation": float(self.max_violation), "steps": self.steps,
            "max_contact_depth_m": self.contact_depth, "contact_depth_pair": self.contact_pair,
            "pass_through_steps": self.contact_steps}
        if self.series:
            out["min_distance_series"] = self.d_series
        return out
