"""The time cap: the policy sees min(t, S) in its observation; the simulation's time is kept."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import typer

import reactdsl.cli  # noqa: F401  (the app first: it imports cli_learning)
from reactdsl.cli_learning import _check_time_cap
from reactdsl.compiler import compile_task
from reactdsl.env import ActionSet, TaskEnv
from reactdsl.graph.checks import nominal_start
from reactdsl.learn.policy import Decider, Policy, RolloutConfig
from reactdsl.sim.state import State
from reactdsl.spec.load import load_task
from reactdsl.world.moving_frames import FrameTree

ROOT = Path(__file__).resolve().parents[3]


class ClockQ(Policy):
    """Action 0 is best while the observed time entry is below 0 (t < T/2), action 1 after."""

    def __init__(self, actions: ActionSet, time_index: int):
        self.actions, self.k = actions, time_index

    def q_values(self, obs: np.ndarray) -> np.ndarray:
        obs = np.atleast_2d(obs)
        q = np.full((len(obs), len(self.actions)), -9.0)
        late = obs[:, self.k] > 0.0
        q[:, 0] = np.where(late, -2.0, -1.0)
        q[:, 1] = np.where(late, -1.0, -2.0)
        return q[0] if len(q) == 1 else q


@pytest.fixture(scope="module")
def lever(tmp_path_factory):
    c = compile_task(ROOT / "tasks" / "lever.yaml", tmp_path_factory.mktemp("timecap"))
    return c, TaskEnv(c, actions=ActionSet.from_task(c, 0, 2))


def test_the_policy_sees_the_capped_time_and_the_state_keeps_its_own(lever) -> None:
    c, env = lever
    q0 = nominal_start(c.symbols)
    late = 0.8 * env.horizon
    env.reset(options={"state": State(q0, np.zeros_like(q0), late, c.graph.start)})
    policy = ClockQ(env.actions, 2 * env.obs_map.nq)
    plain = Decider(policy, env, RolloutConfig(enabled=False)).decide(env.observe())
    capped = Decider(policy, env, RolloutConfig(enabled=False, time_cap_s=0.25 * env.horizon))
    assert plain.action == 1 and capped.decide(env.observe()).action == 0
    assert env.state.t == late
    cfg = RolloutConfig(time_cap_s=29.0)
    assert cfg.to_json()["time_cap_s"] == 29.0 and "time seen up to 29 s" in cfg.describe()
    assert "time_cap_s" not in RolloutConfig().to_json()


def test_a_task_with_moving_frames_refuses_the_cap_with_exit_2() -> None:
    task = load_task(ROOT / "tests" / "fixtures" / "good" / "conveyor.yaml")
    compiled = SimpleNamespace(task=task, world=SimpleNamespace(
        frames=FrameTree.from_specs(task.frames)))
    _check_time_cap(compiled, None)
    with pytest.raises(typer.Exit) as exc:
        _check_time_cap(compiled, 20.0)
    assert exc.value.exit_code == 2
