"""The generated Gymnasium env: checkers, registration, semantics of a step."""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import reactdsl
from reactdsl.env import ActionSet, TaskEnv

from .conftest import LEVER


def test_passes_gymnasium_and_sb3_checkers(lever) -> None:
    env = TaskEnv(lever)
    check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=True)


def test_registered_id_makes_the_env() -> None:
    env = gymnasium.make(reactdsl.ENV_ID, task=str(LEVER))
    assert env.spec is not None and env.spec.id == "reactdsl/Task-v0"
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert info["mode_label"] == "lever=closed"
    env.close()


def test_spaces_follow_the_task(lever) -> None:
    env = TaskEnv(lever)
    n_modes = len(lever.graph.modes)
    assert env.action_space.n == n_modes + lever.task.controller.random_targets
    # the paper's observation has t; left out on request (env/observation.py)
    assert env.observation_space.shape == (2 * lever.world.nq + 1 + n_modes,)
    assert TaskEnv(lever, observe_time=False).observation_space.shape == \
        (2 * lever.world.nq + n_modes,)


def test_reset_is_deterministic_and_in_the_start_mode(lever) -> None:
    env = TaskEnv(lever, observe_time=False)
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=5)
    c, _ = env.reset(seed=6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert env.state.mode == lever.graph.start
    n = lever.world.nq
    assert a[2 * n + lever.graph.start] == 1.0
    timed = TaskEnv(lever)
    t, _ = timed.reset(seed=5)
    np.testing.assert_array_equal(np.delete(t, 2 * n), a)
    assert t[2 * n] == -1.0  # t = 0


def test_a_step_is_one_decision_period_of_simulation(lever) -> None:
    env = TaskEnv(lever)
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(0)
    assert reward == -1.0 and not terminated and not truncated
    assert abs(info["t"] - 1.0 / lever.task.learning.decision_hz) < 1e-9
    for key in ("mode", "mode_label", "braked", "clipped", "min_distance", "violation",
                "switches", "is_success"):
        assert key in info
    assert info["violation"] < 1e-3


def test_the_scripted_sequence_terminates_in_the_goal(lever) -> None:
    """Grasp, then open, from the task's nominal start: terminated with success."""
    from reactdsl.graph.checks import nominal_start
    from reactdsl.sim.state import State

    env = TaskEnv(lever)
    q0 = nominal_start(lever.symbols)
    env.reset(options={"state": State(q0, np.zeros_like(q0), 0.0, lever.graph.start)})
    held = next(m.index for m in lever.graph.modes if m.held())
    goal = lever.graph.goal[0]
    terminated = False
    for a in [held] * 4 + [goal] * 6:
        _, _, terminated, truncated, info = env.step(a)
        if terminated:
            break
    assert terminated and info["is_success"]
    assert info["t"] < 10.0


def test_truncated_at_the_horizon(lever) -> None:
    env = TaskEnv(lever)
    env.reset(seed=1)
    env.sim.state.t = lever.task.learning.horizon_s - 0.5
    _, _, terminated, truncated, _ = env.step(env.action_space.n - 1)
    assert truncated and not terminated


def test_the_action_set_round_trips_and_has_valid_targets(lever) -> None:
    acts = ActionSet.from_task(lever, 7)
    again = ActionSet.from_json(acts.to_json())
    np.testing.assert_array_equal(again.configs, acts.configs)
    assert again.modes == acts.modes
    assert acts.label(0) == "to lever=closed" and acts.label(len(acts) - 1).startswith("to q'")
    same = ActionSet.from_task(lever, 7)
    np.testing.assert_array_equal(same.configs, acts.configs)
    uniform = ActionSet.from_task(lever, 7, 5)
    assert uniform.configs.shape == (5, lever.world.nq)


def test_an_episode_in_any_mode_covers_every_mode(lever) -> None:
    env = TaskEnv(lever, starts="any")
    seen = {env.reset(seed=s)[1]["mode"] for s in range(30)}
    assert seen == set(range(len(lever.graph.modes)))


def test_an_obstacle_added_at_run_time_lasts_until_reset(lever) -> None:
    env = TaskEnv(lever)
    env.reset(seed=2)
    before = len(env.controller.collisions.names)
    env.add_obstacle({"name": "ball", "xyz": [0.3, -0.4, 0.6], "geometry": [{"sphere": 0.05}]})
    assert len(env.controller.collisions.names) == before + 1
    assert env.sim.world is env.world is not lever.world
    env.step(0)
    env.reset(seed=2)
    assert len(env.controller.collisions.names) == before and env.world is lever.world
