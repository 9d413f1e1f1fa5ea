"""Disturbance ``push``: velocity impulses on random robot joints at random times.

``count`` pushes (3 by default) at times uniform in [0.1, 0.9] of the undisturbed episode's
duration. A push picks one or two random robot joints j and adds Δq̇_j = ±u v_max,j with
u ~ U(0.5, 1). The impulse is projected onto the motions the tracked mode allows,
Δ ← (I − J⁺J) Δ with J the mode's equality rows (position rows' Jacobian and velocity rows),
so a held part moves with the gripper (a push that tears the grasp open would be a drop, which
has its own protocol), then scaled down until every |q̇_i| ≤ v_max,i: within the velocity
limits.

A push must also leave the controllers able to stop before a collision (``recoverable``),
as an appearing obstacle must (``obstacle``): with q̇ = q̇₀ + s Δ, every pair of the
controllers' shapes that approaches (ḋ_k < 0 on the capsules, which contain the true shapes)
needs d_k ≥ v_k²/(2 a_k) + v_k Δt, v_k = −ḋ_k, a_k the barrier's design deceleration of the
pair and Δt = ``barrier.SPEED_HORIZON``. Closer than that no controller stops in time: on
``tasks/delta.yaml`` impulses of up to 2.6 rad/s were followed by the tool or a held box
7–19 mm inside the carriers (session 8: 5 of 40 pushed episodes). The largest such s
(bisection, 12 halvings) is applied; a pair that already fails the test before the push is
left out of it (the push does not make it so). The report gives the scale each push kept
(``recoverable_scale``, 1 = untouched).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...control.barrier import SPEED_HORIZON
from ...control.collision import CollisionRows

if TYPE_CHECKING:
    from ...env.task_env import TaskEnv


class Push:
    name = "push"

    def __init__(self, rng: np.random.Generator, reference_s: float, count: int = 3):
        self.rng = rng
        self.times = sorted(float(rng.uniform(0.1, 0.9)) * reference_s for _ in range(count))

    def start(self, env: TaskEnv) -> None:
        self.done: list[dict[str, Any]] = []
        self.events: list[dict[str, Any]] = []
        coords = env.compiled.world.coordinates
        self.robot = np.flatnonzero([c.owner != "object" for c in coords])
        self.vmax = np.array([c.velocity for c in coords], dtype=float)
        self.names = [c.name for c in coords]
        c, spec = env.compiled, env.compiled.task.collision
        # a private copy: the queries here must not move the controllers' GJK warm starts
        self._rows = CollisionRows(c.world, c.collisions, c.graph, spec.margin,
                                   spec.activation_distance) \
            if env.controller.collisions is not None else None

    def _short(self, env: TaskEnv, qd: np.ndarray) -> dict[tuple[str, str], bool]:
        """Per active pair of the controllers' shapes: whether it cannot stop in time."""
        if self._rows is None:
            return {}
        s, ctl = env.state, env.controller
        d, jd, dd, _ = self._rows.rows(s.q, qd, s.t, s.mode, braking=ctl.braking_act)
        v = np.maximum(-dd, 0.0)
        short = d < v * v / (2.0 * ctl.barrier.design(jd)) + v * SPEED_HORIZON
        return dict(zip(self._rows.row_names(), (bool(x) for x in short), strict=True))

    def recoverable(self, env: TaskEnv, delta: np.ndarray, s_max: float) -> float:
        """The largest s ∈ [0, s_max] after which every pair can still stop (module
        docstring)."""
        before = {k for k, bad in self._short(env, env.state.qd).items() if bad}

        def ok(s: float) -> bool:
            return not any(bad and k not in before
                           for k, bad in self._short(env, env.state.qd + s * delta).items())

        if s_max <= 0.0 or ok(s_max):
            return s_max
        lo, hi = 0.0, s_max
        for _ in range(12):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if ok(mid) else (lo, mid)
        return lo

    def _impulse(self, env: TaskEnv) -> tuple[np.ndarray, list[int]]:
        n = len(self.vmax)
        k = int(self.rng.integers(1, 3))
        joints = [int(j) for j in self.rng.choice(self.robot, size=min(k, len(self.robot)),
                                                  replace=False)]
        raw = np.zeros(n)
        for j in joints:
            raw[j] = self.rng.choice([-1.0, 1.0]) * self.rng.uniform(0.5, 1.0) * self.vmax[j]
        s = env.state
        out = env.controller.evaluate(s.mode, s.q, s.qd, s.t)
        rows = env.controller.rows
        jac = np.asarray(out[1])[rows.position[s.mode].equality]
        big_g = np.asarray(out[5])[rows.velocity[s.mode].equality]
        a = np.vstack([jac.reshape(-1, n), big_g.reshape(-1, n)])
        if len(a):
            raw = raw - np.linalg.pinv(a) @ (a @ raw)
        return raw, joints

    def after_step(self, env: TaskEnv) -> None:
        if len(self.done) >= len(self.times) or env.state.t < self.times[len(self.done)] - 1e-9:
            return
        delta, joints = self._impulse(env)
        qd = env.state.qd
        # largest s ∈ [0, 1] with |qd + s Δ| ≤ v_max in every coordinate
        s = 1.0
        for i in np.flatnonzero(np.abs(delta) > 1e-12):
            lim = self.vmax[i] if delta[i] > 0 else -self.vmax[i]
            room = (lim - qd[i]) / delta[i]
            s = min(s, max(0.0, room))
        s_vel = s
        s = self.recoverable(env, delta, s_vel)
        new = qd + s * delta
        env.sim.set_state(qd=new)
        size = float(np.abs(s * delta).max(initial=0.0))
        self.done.append({"t": env.state.t, "joints": [self.names[j] for j in joints],
                          "max_dqd": size,
                          "recoverable_scale": s / s_vel if s_vel > 0 else 1.0})
        self.events.append({"t": env.state.t, "kind": "push",
                            "text": f"push on {', '.join(self.names[j] for j in joints)} "
                                    f"(max |Δq̇| {size:.2f})"})

    def report(self) -> dict[str, Any]:
        return {"planned_s": self.times, "pushes": self.done, "applied": len(self.done),
                "events": self.events}
