"""The full state of a task (paper §III): configuration, velocity, time and tracked mode."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class State:
    q: np.ndarray
    """Configuration (rad or m), the task's flat q."""
    qd: np.ndarray
    """Velocity q̇."""
    t: float
    """Time (s)."""
    mode: int
    """Index of the tracked mode σ."""

    def copy(self) -> State:
        return State(self.q.copy(), self.qd.copy(), self.t, self.mode)
