"""Disturbance ``drop``: a part slips out of the gripper and comes to rest at a placement.

A fixed time ``after_s`` (2 s, as in the paper's DUAL experiment) after an object is first
held, it is put at rest (q̇ = 0 on its coordinates) at the placement it had in the start mode
(for a surface placement: a random point of the region at a random yaw), and the tracked
mode follows (``Simulator.drop``). The rest pose must be valid where the robot is: no body
of the new mode closer than the collision margin on the true shapes; while it is not, the
drop waits for a later control step (at most ``wait_s``). Reported: whether and when the drop
happened, and the time from the drop to the next grasp of the object (the re-grasp).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...world.rest_pose import surface_rest
from .measure import true_shape_checker

if TYPE_CHECKING:
    from ...env.task_env import TaskEnv


class Drop:
    name = "drop"

    def __init__(self, rng: np.random.Generator, after_s: float = 2.0, wait_s: float = 5.0):
        self.rng = rng
        self.after_s = after_s
        self.wait_s = wait_s

    def start(self, env: TaskEnv) -> None:
        self.obj: str | None = None
        self.grasped_t: float | None = None
        self.drop_t: float | None = None
        self.regrasp_t: float | None = None
        self.placement = ""
        self.events: list[dict[str, Any]] = []
        self._checker = None

    def _held(self, env: TaskEnv) -> list[str]:
        states = env.compiled.graph.modes[env.state.mode].states
        return [o for o, s in states if isinstance(s, frozenset)]

    def _rest(self, env: TaskEnv, obj: str) -> tuple[str, np.ndarray, int] | None:
        """(placement, object coordinates, mode) of a valid rest state, or None."""
        c = env.compiled
        start_states = dict(c.graph.modes[c.graph.start].states)
        spec = next(o for o in c.task.objects if o.name == obj)
        name = start_states.get(obj)
        if not isinstance(name, str):  # held at the start: its first placement
            name = next(iter(spec.placements))
        pl = spec.placements[name]
        if pl.kind == "q":
            q_obj = np.asarray(pl.q, dtype=float)
        else:
            reg = pl.region
            x = self.rng.uniform(*reg.x) if reg.x else 0.0
            y = self.rng.uniform(*reg.y) if reg.y else 0.0
            yaw = self.rng.uniform(*reg.yaw) if reg.yaw else self.rng.uniform(-np.pi, np.pi)
            q_obj = surface_rest(c.world.frames, spec, pl, x, y, yaw, env.state.t)
        states = dict(c.graph.modes[env.state.mode].states)
        states[obj] = name
        mode = next((m.index for m in c.graph.modes if dict(m.states) == states), None)
        if mode is None:
            return None
        idx = [i for i, co in enumerate(c.world.coordinates)
               if co.owner == "object" and co.owner_name == obj]
        q = env.state.q.copy()
        q[idx] = q_obj
        if self._checker is None or self._checker.world is not env.world:
            self._checker = true_shape_checker(env)
        d = self._checker.rows(q, np.zeros_like(q), env.state.t, mode)[0]
        if len(d) and d.min() < c.task.collision.margin:
            return None
        return name, q_obj, mode

    def after_step(self, env: TaskEnv) -> None:
        t = env.state.t
        held = self._held(env)
        if self.grasped_t is None:
            if held:
                self.obj, self.grasped_t = held[0], t
            return
        if self.drop_t is None:
            if self.obj not in held or t < self.grasped_t + self.after_s - 1e-9:
                return
            if t > self.grasped_t + self.after_s + self.wait_s:
                return
            rest = self._rest(env, self.obj)
            if rest is None:
                return
            self.placement, q_obj, _ = rest
            env.sim.drop(self.obj, self.placement, q_obj)
            self.drop_t = t
            self.events.append({"t": t, "kind": "drop",
                                "text": f"{self.obj} dropped to {self.placement}"})
            return
        if self.regrasp_t is None and self.obj in held:
            self.regrasp_t = t
            self.events.append({"t": t, "kind": "regrasp", "text": f"{self.obj} held again"})

    def report(self) -> dict[str, Any]:
        return {"object": self.obj, "first_grasp_s": self.grasped_t, "drop_s": self.drop_t,
                "placement": self.placement, "applied": self.drop_t is not None,
                "regrasp_s": self.regrasp_t,
                "drop_to_regrasp_s": None if self.drop_t is None or self.regrasp_t is None
                else self.regrasp_t - self.drop_t,
                "events": self.events}
