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

``skip_idle`` (off by default, ``learning.rollout.skip_idle``): the cycle of length one. When
the state is at rest (every |q̇| ≤ ``sim.stall.SPEED``) in the mode of the last decision, the
last decision's controller has reached or stalled at its fixed point; the controllers are
deterministic, so choosing it again cannot change the state. That action is left out of this
decision (greedy and rollout alike; unless it is the only one left). Measured on pr2: a
policy chose the same random target until the time limit, at rest in the start mode, in 38 of
its 74 failures.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...env.task_env import TaskEnv
from ...sim.stall import SPEED
from ...sim.state import State
from .bundle import Policy

if TYPE_CHECKING:
    from ...spec.learning import LearningSpec


@dataclass(frozen=True)
class RolloutConfig:
    enabled: bool = True
    actions: int = 4
    steps: int = 4
    gamma: float = 0.95
    skip_idle: bool = False

    @classmethod
    def from_spec(cls, learning: LearningSpec, *, enabled: bool = True,
                  actions: int | None = None, steps: int | None = None,
                  skip_idle: bool | None = None) -> RolloutConfig:
        """The task's ``learning.rollout`` and γ; ``enabled=False`` turns it off; ``actions``,
        ``steps``, ``skip_idle``: override the task's (None: the task's)."""
        r = learning.rollout
        return cls(enabled and r.enabled, r.actions if actions is None else actions,
                   r.steps if steps is None else steps, learning.gamma,
                   r.skip_idle if skip_idle is None else skip_idle)

    def describe(self) -> str:
        """'on (top 4 x 4 decisions)' or 'off' (', idle actions skipped')."""
        text = f"on (top {self.actions} x {self.steps} decisions)" if self.enabled else "off"
        return text + (", idle actions skipped" if self.skip_idle else "")

    def to_json(self) -> dict:
        out = {"enabled": self.enabled, "actions": self.actions, "steps": self.steps}
        return out | {"skip_idle": True} if self.skip_idle else out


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
        self.policy = policy
        self.env = env
        self.config = config
        self._sim_env: TaskEnv | None = None
        self._last: tuple[int, int] | None = None
        """(action, tracked mode) of the last decision of this episode."""

    def reset(self) -> None:
        """A new episode: forget the last decision."""
        self._last = None

    def _idle(self) -> int | None:
        """The last decision's action when the state is at rest in its mode (``skip_idle``)."""
        if not self.config.skip_idle or self._last is None:
            return None
        s = self.env.state
        action, mode = self._last
        if s.mode != mode or float(np.abs(s.qd).max(initial=0.0)) > SPEED:
            return None
        return action

    def _shadow(self) -> TaskEnv:
        if self._sim_env is None:
            e = self.env
            self._sim_env = TaskEnv(e.compiled, actions=e.actions, solver=None)
        return self._sim_env

    def decide(self, obs: np.ndarray) -> Decision:
        d = self._decide(obs)
        self._last = (d.action, self.env.state.mode)
        return d

    def _decide(self, obs: np.ndarray) -> Decision:
        q = self.policy.masked_q(obs)
        idle = self._idle()
        if idle is not None and int(np.isfinite(q).sum()) > 1:
            q = q.copy()
            q[idle] = -np.inf
        order = np.argsort(-q, kind="stable")
        if not self.config.enabled or self.config.actions <= 1:
            return Decision(int(order[0]), q, {})
        start = self.env.clone_state()
        top = order[: min(self.config.actions, int(np.isfinite(q).sum()))]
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
