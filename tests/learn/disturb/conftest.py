"""The lever task compiled once, a scripted decider and a short-horizon env for the
disturbance tests (the disturbances, not the policy, are under test)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.env.task_env import TaskEnv
from reactdsl.learn.policy.rollout import Decision

ROOT = Path(__file__).resolve().parents[3]
LEVER = ROOT / "tasks" / "lever.yaml"


class Scripted:
    """Decides a fixed action sequence (the last one repeats)."""

    def __init__(self, n_actions: int, seq: list[int]):
        self.n, self.seq, self.i = n_actions, seq, 0

    def reset(self) -> None:
        """A new episode: the sequence starts again."""
        self.i = 0

    def decide(self, obs) -> Decision:
        a = self.seq[min(self.i, len(self.seq) - 1)]
        self.i += 1
        return Decision(a, np.zeros(self.n), {})


@pytest.fixture(scope="session")
def lever(tmp_path_factory: pytest.TempPathFactory):
    return compile_task(LEVER, tmp_path_factory.mktemp("disturb-lever"))


@pytest.fixture
def env(lever) -> TaskEnv:
    e = TaskEnv(lever)
    e.horizon = 7.0
    return e


@pytest.fixture
def start(env):
    return env.sampler.sample(np.random.default_rng([0, 0]))


@pytest.fixture
def script(env):
    """script([a, b, …]): a decider playing that sequence."""
    return lambda seq: Scripted(len(env.actions), seq)


@pytest.fixture
def grasp(lever) -> int:
    """Action (= mode index) of the grasp mode."""
    return next(m.index for m in lever.graph.modes if m.grasps())


@pytest.fixture
def open_(lever) -> int:
    return [m.label for m in lever.graph.modes].index("lever=open")
