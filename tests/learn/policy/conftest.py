"""A policy with fixed Q-values, for decision tests whose greedy choice must be known."""

from __future__ import annotations

import numpy as np
import pytest

from reactdsl.env import ActionSet
from reactdsl.learn.policy import Policy


class FixedQ(Policy):
    """Q(s, ·) = a fixed vector."""

    def __init__(self, q: np.ndarray, actions: ActionSet):
        self.q, self.actions = np.asarray(q, dtype=float), actions

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        return self.q.copy() if np.ndim(obs) == 1 else np.tile(self.q, (len(obs), 1))

    def check_observation(self, shape: tuple[int, ...]) -> None:
        """No network: it takes observations of any shape."""


@pytest.fixture
def fixed_q() -> type[FixedQ]:
    return FixedQ


class ModeQ(FixedQ):
    """Q(s, ·) = a fixed vector plus a value per tracked mode (read from the observation's
    one-hot), so that plans ending in a better mode bootstrap higher."""

    def __init__(self, q: np.ndarray, actions: ActionSet, by_mode: np.ndarray):
        super().__init__(q, actions)
        self.by_mode = np.asarray(by_mode, dtype=float)

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        obs = np.atleast_2d(obs)
        mode = np.argmax(obs[:, -len(self.by_mode):], axis=1)
        out = self.q[None, :] + self.by_mode[mode][:, None]
        return out[0] if len(out) == 1 else out


@pytest.fixture
def mode_q() -> type[ModeQ]:
    return ModeQ
