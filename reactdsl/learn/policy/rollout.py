"""Decisions at run time: the greedy action, or the best of the top-k after a short rollout.

Greedy: a* = argmax_a Q(s, a), over the actions s allows when the policy has an action mask
(``env.action_mask``; then the candidates and every max below range over those too).

Rollout (on by default, ``learning.rollout``; docs/dsl.md, `learning`): for each of the k
actions with the highest Q(s, ·), simulate from a copy of the current state that controller
for ``steps`` decisions (stopping in the goal set), and score it by the n-step return

    G(a) = Σ_{i<n} γ^i r_i + γ^n max_a' Q(s_n, a')   (no bootstrap when s_n is in the goal set)

with r = −1 per decision, so G counts (discounted) decisions to the goal. The action with the
highest G is taken; ties keep the Q order. The candidate is kept for the whole rollout rather
than followed by the greedy policy: a controller usually needs more than one decision to reach
its target (grasping the lever takes ~2 s), and the greedy continuation is exactly what cycles
in the paper's failure mode (two controllers whose Q-values are both over-estimated, taking
turns). The simulation is the same deterministic controller and integrator the real step uses.

Repeats (``learning.rollout.avoid_repeats``, off by default; greedy decisions too): the
actions already taken in this episode from a matching earlier state (``revisits``) are left
out of the candidates, unless that leaves none.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...env.task_env import TaskEnv
from ...sim.state import State
from .bundle import Policy
from .revisits import Revisits

if TYPE_CHECKING:
    from ...spec.learning import LearningSpec


@dataclass(frozen=True)
class RolloutConfig:
    enabled: bool = True
    actions: int = 4
    steps: int = 4
    gamma: float = 0.95
    avoid_repeats: bool = False

    @classmethod
    def from_spec(cls, learning: LearningSpec, *, enabled: bool = True,
                  actions: int | None = None, steps: int | None = None,
                  avoid_repeats: bool | None = None) -> RolloutConfig:
        """The task's ``learning.rollout`` and γ; ``enabled=False`` turns it off; ``actions``,
        ``steps``, ``avoid_repeats``: override the task's (None: the task's)."""
        r = learning.rollout
        return cls(enabled and r.enabled, r.actions if actions is None else actions,
                   r.steps if steps is None else steps, learning.gamma,
                   r.avoid_repeats if avoid_repeats is None else avoid_repeats)

    def describe(self) -> str:
        """'on (top 4 x 4 decisions)' or 'off', and ', avoiding repeats'."""
        out = f"on (top {self.actions} x {self.steps} decisions)" if self.enabled else "off"
        return out + (", avoiding repeats" if self.avoid_repeats else "")

    def to_json(self) -> dict:
        return {"enabled": self.enabled, "actions": self.actions, "steps": self.steps,
                "avoid_repeats": self.avoid_repeats}


@dataclass
class Decision:
    action: int
    q_values: np.ndarray
    """Q(s, ·); −inf at the actions the policy's mask forbids."""
    scores: dict[int, float]
    """G(a) of each rolled-out action (empty without rollout)."""


class Decider:
    """Chooses actions for ``env``'s current state; rollouts run in a private copy."""

    def __init__(self, policy: Policy, env: TaskEnv, config: RolloutConfig):
        policy.check_observation(env.observation_space.shape)
        self.policy = policy
        self.env = env
        self.config = config
        self._sim_env: TaskEnv | None = None
        self.revisits = Revisits(env.compiled) if config.avoid_repeats else None

    def reset(self) -> None:
        """A new episode begins (forgets the states of the last one)."""
        if self.revisits is not None:
            self.revisits.clear()

    def _shadow(self) -> TaskEnv:
        if self._sim_env is None:
            e = self.env
            self._sim_env = TaskEnv(e.compiled, actions=e.actions, solver=None,
                                    observe_time=e.obs_map.time)
        return self._sim_env

    def decide(self, obs: np.ndarray) -> Decision:
        d = self._decide(obs)
        if self.revisits is not None:
            self.revisits.record(self.env.state, d.action)
        return d

    def _decide(self, obs: np.ndarray) -> Decision:
        q = self.policy.masked_q(obs)
        order = np.argsort(-q, kind="stable")
        order = order[: int(np.isfinite(q).sum()) or len(order)]
        if self.revisits is not None:
            taken = self.revisits.taken(self.env.state)
            fresh = np.array([a for a in order if int(a) not in taken], dtype=order.dtype)
            if fresh.size:
                order = fresh
        if not self.config.enabled or self.config.actions <= 1:
            return Decision(int(order[0]), q, {})
        start = self.env.clone_state()
        top = order[: self.config.actions]
        scores = {int(a): self.score(start, int(a)) for a in top}
        # max keeps the first of equal scores, and the dict is in Q order
        return Decision(max(scores, key=scores.__getitem__), q, scores)

    def score(self, start: State, action: int) -> float:
        env = self._shadow()
        # obstacles that appeared at run time are in the rollouts too
        obs, _ = env.reset(options={"state": start, "world": self.env.world})
        g, discount = 0.0, 1.0
        for _ in range(self.config.steps):
            obs, r, terminated, truncated, _ = env.step(action)
            g += discount * r
            discount *= self.config.gamma
            if terminated:
                return g
            if truncated:
                break
        return g + discount * float(np.max(self.policy.masked_q(obs)))
