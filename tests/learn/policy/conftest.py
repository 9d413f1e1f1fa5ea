"""A policy with fixed Q-values, for decision tests whose greedy choice must be known."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import CompiledTask, compile_task
from reactdsl.env import ActionSet, TaskEnv
from reactdsl.graph.checks import nominal_start
from reactdsl.learn.policy import Policy
from reactdsl.sim.state import State

ROOT = Path(__file__).resolve().parents[3]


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


@pytest.fixture(scope="module")
def lever_task(tmp_path_factory) -> CompiledTask:
    return compile_task(ROOT / "tasks" / "lever.yaml", tmp_path_factory.mktemp("lever"))


def _grasp(c: CompiledTask, decisions: int) -> tuple[TaskEnv, int]:
    """The lever env (2 random targets) after ``decisions`` of the grasp from the nominal
    start, and the grasped mode."""
    env = TaskEnv(c, actions=ActionSet.from_task(c, 0, 2))
    q0 = nominal_start(c.symbols)
    env.reset(options={"state": State(q0, np.zeros_like(q0), 0.0, c.graph.start)})
    held = next(m.index for m in c.graph.modes if m.held())
    for _ in range(decisions):
        env.step(held)
    assert env.state.mode == held
    return env, held


@pytest.fixture(scope="session")
def grasp_lever() -> Callable[[CompiledTask, int], tuple[TaskEnv, int]]:
    return _grasp
