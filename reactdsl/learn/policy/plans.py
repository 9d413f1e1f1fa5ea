"""Short open-loop plans for the roll-out: controllers run one after another, and what they did.

A plan is a sequence of (action, decisions): ``((a, n),)`` is the roll-out of one candidate,
``((j, r), (a, n))`` a detour (random target j for r decisions, then a for n). Running it from
a copy of the state gives the n-step pieces of the return

    G = Σ_{i<N} γ^i r_i + γ^N V(s_N)        (N = Σ decisions; r = −1 per decision)

without the bootstrap V(s_N): ``Outcome.reward`` is the sum, ``Outcome.discount`` is γ^N
(0 once the goal set is reached: no bootstrap there), and the caller chooses V.

*Standstill*: a plan whose end state is its start state again (the same tracked mode, every
observed entry but t within ``tolerance`` in the normalised units of ``env.observation``) in
a world where nothing depends on t (no moving frame) has led nowhere: the dynamics are the
same at every t, so the next decision sees the state it saw and, being deterministic, takes
the same plan again, forever. Its bootstrap is the best return of the plans from that same
state that do move (``Decider``), never Q(s_N), which only restates Q(s): waiting and then
doing the best thing is always worse than doing it now. Measured on pr2 (docs/results.md,
session 12): staying in a held grasp moves the observation by ~1e-13, a controller stalled
against a collision by 1e-12–1e-3, while moving roll-outs move it by ≥ 1e-2; a robot creeping
to rest against the door (pr2 seed 2, start mode) moved it by 0.7–2.2e-3, about the default
tolerance, and is not always caught.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...env.task_env import TaskEnv
from ...sim.state import State

Plan = tuple[tuple[int, int], ...]
"""(action, decisions) pairs, run in order."""


@dataclass(frozen=True)
class Outcome:
    reward: float
    """Σ γ^i r_i over the plan's decisions (−1 each, discounted)."""
    discount: float
    """γ^N after N decisions; 0 when the plan ended in the goal set (nothing to bootstrap)."""
    obs: np.ndarray
    """The observation where the plan ended."""
    mode: int
    """The tracked mode where it ended."""
    still: bool
    """A standstill (see the module docstring)."""


class PlanRunner:
    """Runs plans from a state in a private copy of ``env`` (the real state is not touched).
    ``tolerance``: the standstill bound on observed entries (0: never a standstill)."""

    def __init__(self, env: TaskEnv, gamma: float, tolerance: float = 0.0):
        self.env = env
        self.gamma = gamma
        self._shadow: TaskEnv | None = None
        # a moving frame makes t part of the physics: no state recurs
        moving = bool(env.compiled.world.frames.moving())
        self.tolerance = 0.0 if moving else float(tolerance)
        self._physical = np.ones(env.obs_map.dim, dtype=bool)
        if env.obs_map.time_index is not None:
            self._physical[env.obs_map.time_index] = False

    def _env(self) -> TaskEnv:
        if self._shadow is None:
            e = self.env
            self._shadow = TaskEnv(e.compiled, actions=e.actions, solver=None,
                                   observe_time=e.obs_map.time)
        return self._shadow

    def run(self, start: State, plan: Plan) -> Outcome:
        env = self._env()
        # obstacles that appeared at run time are in the plans too
        obs0, _ = env.reset(options={"state": start, "world": self.env.world})
        obs, g, discount = obs0, 0.0, 1.0
        for action, decisions in plan:
            for _ in range(decisions):
                obs, r, terminated, truncated, _ = env.step(action)
                g += discount * r
                discount *= self.gamma
                if terminated:
                    return Outcome(g, 0.0, obs, int(env.state.mode), False)
                if truncated:
                    return Outcome(g, discount, obs, int(env.state.mode), False)
        mode = int(env.state.mode)
        return Outcome(g, discount, obs, mode, self._still(obs0, obs, start.mode, mode))

    def _still(self, obs0: np.ndarray, obs: np.ndarray, mode0: int, mode: int) -> bool:
        if self.tolerance <= 0.0 or mode != mode0:
            return False
        d = np.abs(obs[self._physical].astype(float) - obs0[self._physical].astype(float))
        return bool(np.max(d, initial=0.0) <= self.tolerance)
