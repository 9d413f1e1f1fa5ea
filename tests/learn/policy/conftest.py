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
