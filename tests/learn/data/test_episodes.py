"""One data episode: random streams, the action schedule, transitions, ends, determinism."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from reactdsl.env import ActionSet, TaskEnv
from reactdsl.learn.data import (
    EpisodeArrays,
    GenerationConfig,
    action_schedule,
    data_episode,
    episode_streams,
)
from reactdsl.learn.data.episodes import masked_schedule


def runs(schedule: np.ndarray) -> list[int]:
    """Lengths of the runs of equal consecutive entries."""
    change = np.flatnonzero(np.diff(schedule)) + 1
    return np.diff(np.concatenate([[0], change, [len(schedule)]])).tolist()


def test_streams_depend_on_seed_and_index_only():
    def draw(seed, i):
        start, action = episode_streams(seed, i)
        return start.integers(2**63), action.integers(2**63)

    assert draw(3, 5) == draw(3, 5)
    values = {draw(s, i) for s in (0, 1) for i in range(50)}
    assert len(values) == 100
    start, action = draw(3, 5)
    assert start != action


def test_schedule_holds_each_action_one_plus_repeat_decisions():
    rng = np.random.default_rng(0)
    fixed = action_schedule(rng, 5, (2, 2), 30)
    assert fixed.shape == (30,) and fixed.dtype == np.int64
    assert np.all(fixed == np.repeat(fixed[::3], 3))
    # with many actions, two runs of the same action in a row are (almost) impossible, so the
    # run lengths are the drawn 1 + r, r ~ U{0..4}, the last one possibly cut
    long = action_schedule(rng, 10**9, (0, 4), 5000)
    lengths = runs(long)
    assert set(lengths[:-1]) == {1, 2, 3, 4, 5}
    assert 1 <= lengths[-1] <= 5
    counts = np.bincount(lengths[:-1])[1:]
    assert counts.min() > 0.8 * counts.mean()


def test_schedule_actions_are_uniform():
    sched = action_schedule(np.random.default_rng(1), 4, (0, 0), 20000)
    counts = np.bincount(sched, minlength=4)
    assert set(np.unique(sched)) == {0, 1, 2, 3}
    assert np.all(np.abs(counts / 20000 - 0.25) < 0.02)


class FakeEnv:
    """The part of TaskEnv an episode uses: the state is a counter, the goal is reached at
    ``goal_after`` steps (or never), truncation after ``horizon`` steps; resets whose seed is
    even start in the goal set."""

    starts = "any"
    actions = SimpleNamespace(mask=None)

    def __init__(self, goal_after: int | None = None, horizon: int = 100):
        self.goal_after, self.horizon = goal_after, horizon
        self.action_space = SimpleNamespace(n=3)
        self.resets: list[int] = []

    def reset(self, *, seed: int):
        self.resets.append(seed)
        self.k = 0
        return self._obs(), {"is_success": seed % 2 == 0}

    def _obs(self) -> np.ndarray:
        return np.array([self.k, 0.5], dtype=np.float32)

    def step(self, action):
        assert 0 <= int(action) < 3
        self.k += 1
        terminated = self.goal_after is not None and self.k >= self.goal_after
        return self._obs(), -1.0, terminated, self.k >= self.horizon, {}


def config(max_steps: int) -> GenerationConfig:
    return GenerationConfig(episodes=10, max_steps=max_steps, repeat=(0, 3), seed=5)


@pytest.mark.parametrize("env, max_steps, length, done", [
    (FakeEnv(), 7, 7, False),                   # cut after max_steps decisions
    (FakeEnv(goal_after=4), 7, 4, True),        # terminated: done = 1
    (FakeEnv(horizon=3), 7, 3, False),          # truncated by the time limit: done = 0
    (FakeEnv(goal_after=3, horizon=3), 7, 3, True),
])
def test_episode_ends_and_dones(env, max_steps, length, done):
    ep = data_episode(env, 2, config(max_steps))
    assert len(ep) == length
    assert ep.dones.tolist() == [False] * (length - 1) + [done]
    assert np.all(ep.rewards == -1) and ep.rewards.dtype == np.float32
    assert np.all(ep.episodes == 2)
    assert ep.observations[:, 0].tolist() == list(range(length))
    assert np.array_equal(ep.next_observations[:-1], ep.observations[1:])
    _, action_rng = episode_streams(5, 2)
    assert np.array_equal(ep.actions, action_schedule(action_rng, 3, (0, 3), max_steps)[:length])
    # the start was redrawn until it was outside the goal set
    assert env.resets[-1] % 2 == 1 and all(s % 2 == 0 for s in env.resets[:-1])


def test_episode_needs_any_mode_starts():
    env = FakeEnv()
    env.starts = "start"
    with pytest.raises(ValueError, match="starts='any'"):
        data_episode(env, 0, config(3))


def test_episode_arrays_check_shapes_and_concatenate():
    one = EpisodeArrays(np.zeros((2, 3)), [0, 1], [-1, -1], np.zeros((2, 3)), [0, 1], [4, 4])
    assert one.observations.dtype == np.float32 and one.dones.dtype == np.bool_
    assert one.terminal == 1
    both = EpisodeArrays.concatenate([one, one])
    assert len(both) == 4 and both.episodes.tolist() == [4, 4, 4, 4]
    with pytest.raises(ValueError, match="next_observations"):
        EpisodeArrays(np.zeros((2, 3)), [0, 1], [-1, -1], np.zeros((2, 2)), [0, 1], [4, 4])
    with pytest.raises(ValueError, match="rewards"):
        EpisodeArrays(np.zeros((2, 3)), [0, 1], [-1], np.zeros((2, 3)), [0, 1], [4, 4])


def test_lever_episodes_are_reproducible_whatever_ran_before(lever):
    cfg = GenerationConfig(episodes=10, max_steps=3, repeat=(0, 2), seed=7)
    env = TaskEnv(lever.compiled, actions=lever.actions, starts="any")
    in_a_row = [data_episode(env, i, cfg) for i in (0, 1, 2, 3, 1)]
    for i, got in zip((0, 1, 2, 3, 1), in_a_row, strict=True):
        alone = data_episode(TaskEnv(lever.compiled, actions=lever.actions, starts="any"), i, cfg)
        for name in EpisodeArrays.FIELDS:
            assert np.array_equal(getattr(got, name), getattr(alone, name)), (i, name)
    first = in_a_row[0]
    assert 1 <= len(first) <= 3
    assert first.observations.shape[1] == env.observation_space.shape[0]
    assert np.array_equal(first.next_observations[:-1], first.observations[1:])
    # the starts are not in the goal set (the lever's goal set is its goal mode)
    n_modes = len(lever.compiled.graph.modes)
    for ep in in_a_row:
        start_mode = int(np.argmax(ep.observations[0, -n_modes:]))
        assert start_mode not in lever.compiled.graph.goal


def test_masked_episodes_take_only_actions_their_mode_allows(lever):
    masked = ActionSet.from_task(lever.compiled, 0, mask="reachable")
    cfg = GenerationConfig(episodes=10, max_steps=12, repeat=(0, 2), seed=3)
    env = TaskEnv(lever.compiled, actions=masked, starts="any")
    eps = [data_episode(env, i, cfg) for i in range(6)]
    data = EpisodeArrays.concatenate(eps)
    allowed = masked.mask.of_obs(data.observations)
    assert allowed[np.arange(len(data)), data.actions].all()
    # the lever's start mode forbids a switch to the goal: a real restriction was applied
    assert not allowed.all()
    again = data_episode(TaskEnv(lever.compiled, actions=masked, starts="any"), 4, cfg)
    assert np.array_equal(again.actions, eps[4].actions)
    u, starts = masked_schedule(np.random.default_rng(0), (1, 1), 7)
    assert starts.tolist() == [True, False, True, False, True, False, True]
    assert np.all((0 <= u) & (u < 1)) and u[0] == u[1] != u[2]
