"""A ``gymnasium.Env`` that only carries spaces, for constructing SB3 algorithms offline.

Stable-Baselines3 derives ``observation_space``/``action_space`` from the environment passed to
the algorithm's constructor; there is no constructor that takes the spaces alone (``env=None`` is
only accepted by ``load``). Offline training never interacts with an environment, so this stub
gives SB3 the spaces and raises if anything tries to reset or step it — which would mean that
online collection (``learn()``) was started by mistake. The real task environment
(``reactdsl/env/``) replaces it once it exists; any env with the same spaces is interchangeable.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class SpacesOnlyEnv(gym.Env[np.ndarray, np.int64]):
    """Box(obs_dim) observations and Discrete(n_actions) actions; cannot be reset or stepped.

    :param observation_space: a 1-D float32 ``Box`` (unbounded by default via ``from_dims``).
    :param action_space: a ``Discrete`` space.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Discrete) -> None:
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise TypeError(f"need a 1-D Box observation space, got {observation_space!r}")
        if not isinstance(action_space, spaces.Discrete):
            raise TypeError(f"need a Discrete action space, got {action_space!r}")
        self.observation_space = observation_space
        self.action_space = action_space

    @classmethod
    def from_dims(cls, obs_dim: int, n_actions: int) -> SpacesOnlyEnv:
        """Unbounded float32 ``Box((obs_dim,))`` and ``Discrete(n_actions)``."""
        if obs_dim < 1 or n_actions < 1:
            raise ValueError(f"obs_dim and n_actions must be ≥ 1 (got {obs_dim}, {n_actions})")
        box = spaces.Box(-np.inf, np.inf, shape=(obs_dim,), dtype=np.float32)
        return cls(box, spaces.Discrete(n_actions))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        raise RuntimeError(
            "SpacesOnlyEnv only provides spaces for offline training; it cannot be reset "
            "(use the task's real environment for online learning or evaluation)"
        )

    def step(self, action: Any) -> Any:
        raise RuntimeError(
            "SpacesOnlyEnv only provides spaces for offline training; it cannot be stepped "
            "(use the task's real environment for online learning or evaluation)"
        )
