"""GenerationConfig: validation, the task's learning section, shards, JSON."""

from __future__ import annotations

import pytest

from reactdsl.learn.data import GenerationConfig
from reactdsl.spec.learning import LearningSpec


def test_from_spec_takes_the_learning_section_then_overrides():
    learning = LearningSpec(episodes=30, max_steps=50, repeat=[1, 3], seed=4)
    cfg = GenerationConfig.from_spec(learning)
    assert cfg == GenerationConfig(episodes=30, max_steps=50, repeat=(1, 3), seed=4)
    assert cfg.episodes_per_shard == 16
    over = GenerationConfig.from_spec(learning, seed=9, episodes_per_shard=4)
    assert (over.seed, over.episodes_per_shard, over.episodes) == (9, 4, 30)
    with pytest.raises(TypeError, match="unknown"):
        GenerationConfig.from_spec(learning, epochs=3)


@pytest.mark.parametrize("kwargs, match", [
    ({"episodes": 0}, "episodes"),
    ({"max_steps": -1}, "max_steps"),
    ({"episodes_per_shard": 0}, "episodes_per_shard"),
    ({"seed": -1}, "seed"),
    ({"repeat": (3, 1)}, "repeat"),
    ({"repeat": (-1, 1)}, "repeat"),
    ({"episodes": 2.5}, "episodes"),
])
def test_bad_values_are_value_errors(kwargs, match):
    values = {"episodes": 4, "max_steps": 3, "repeat": (0, 2), "seed": 0, **kwargs}
    with pytest.raises(ValueError, match=match):
        GenerationConfig(**values)


def test_shards_cover_the_episodes_once_and_json_round_trips():
    cfg = GenerationConfig(episodes=10, max_steps=3, repeat=[0, 2], seed=1, episodes_per_shard=4)
    assert cfg.repeat == (0, 2)
    assert cfg.n_shards == 3
    assert [list(cfg.shard_episodes(k)) for k in range(3)] == [
        [0, 1, 2, 3], [4, 5, 6, 7], [8, 9]]
    with pytest.raises(IndexError):
        cfg.shard_episodes(3)
    assert GenerationConfig.from_json(cfg.to_json()) == cfg
