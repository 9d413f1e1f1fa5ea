"""Rollout decisions: the best n-step return among the top-k actions, not the argmax."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.env import ActionSet, TaskEnv
from reactdsl.graph.checks import nominal_start
from reactdsl.learn.episode import back_and_forth
from reactdsl.learn.policy import Decider, RolloutConfig
from reactdsl.sim.state import State

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def held_env(tmp_path_factory):
    """The lever env in the grasped mode, reached from the nominal start by the grasp."""
    c = compile_task(ROOT / "tasks" / "lever.yaml", tmp_path_factory.mktemp("rollout"))
    env = TaskEnv(c, actions=ActionSet.from_task(c, 0, 2))
    q0 = nominal_start(c.symbols)
    env.reset(options={"state": State(q0, np.zeros_like(q0), 0.0, c.graph.start)})
    held = next(m.index for m in c.graph.modes if m.held())
    for _ in range(4):
        env.step(held)
    assert env.state.mode == held
    return env, held, c.graph.goal[0]


def test_rollout_overrules_a_wrong_argmax(held_env, fixed_q) -> None:
    env, held, goal = held_env
    start = env.clone_state()
    q = np.full(len(env.actions), -8.0)
    q[held] = -5.0     # greedy: stay in the grasp (never reaches the goal)
    q[goal] = -6.0     # second best: open the lever (reaches the goal in ~3 s)
    policy = fixed_q(q, env.actions)
    greedy = Decider(policy, env, RolloutConfig(enabled=False)).decide(env.observe())
    assert greedy.action == held and greedy.scores == {}
    dec = Decider(policy, env, RolloutConfig(actions=2, steps=4)).decide(env.observe())
    assert dec.action == goal
    assert dec.scores[goal] > dec.scores[held]
    assert -4.0 <= dec.scores[goal] < 0.0   # reached within the rollout: no bootstrap
    np.testing.assert_array_equal(env.state.q, start.q)  # the real state is untouched


def test_back_and_forth_counts_a_b_a() -> None:
    assert back_and_forth([1, 2, 1, 2, 2, 3]) == 2
    assert back_and_forth([1, 1, 1]) == 0
    assert back_and_forth([]) == 0


def test_rollout_config_overrides_the_tasks_size_only_where_given(held_env) -> None:
    env, _, _ = held_env
    learning = env.compiled.task.learning
    task = RolloutConfig.from_spec(learning)
    assert (task.actions, task.steps) == (learning.rollout.actions, learning.rollout.steps)
    cfg = RolloutConfig.from_spec(learning, actions=8)
    assert (cfg.actions, cfg.steps, cfg.gamma) == (8, learning.rollout.steps, learning.gamma)
    assert RolloutConfig.from_spec(learning, enabled=False, steps=2).describe() == "off"
    assert cfg.describe() == f"on (top 8 x {learning.rollout.steps} decisions)"


def test_a_masked_policy_never_picks_or_rolls_out_a_forbidden_action(held_env, fixed_q) -> None:
    env, held, goal = held_env
    c = env.compiled
    masked = ActionSet.from_task(c, 0, 2, mask="reachable")
    start_env = TaskEnv(c, actions=masked)
    q0 = nominal_start(c.symbols)
    obs, _ = start_env.reset(options={"state": State(q0, np.zeros_like(q0), 0.0,
                                                     c.graph.start)})
    q = np.linspace(-9.0, -3.0, len(masked))
    q[goal] = 0.0      # the best Q, but the goal is no neighbour of the start mode
    q[held] = -1.0
    greedy = Decider(fixed_q(q, masked), start_env, RolloutConfig(enabled=False)).decide(obs)
    assert greedy.action == held and greedy.q_values[goal] == -np.inf
    n_allowed = len(masked.allowed_in(c.graph.start))
    wide = Decider(fixed_q(q, masked), start_env, RolloutConfig(actions=len(masked), steps=1))
    dec = wide.decide(obs)
    assert goal not in dec.scores and len(dec.scores) == n_allowed < len(masked)
    assert np.isfinite(list(dec.scores.values())).all()
    # the same Q without the mask: the goal switch is chosen
    unmasked = ActionSet(masked.modes, masked.configs)
    assert Decider(fixed_q(q, unmasked), start_env,
                   RolloutConfig(enabled=False)).decide(obs).action == goal
