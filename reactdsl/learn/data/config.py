"""What an offline data set is made of: how many episodes, how long, how actions repeat, seed."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ...spec.learning import LearningSpec


@dataclass(frozen=True)
class GenerationConfig:
    """Parameters of offline data generation (paper §V-A; defaults in ``LearningSpec``).

    :param episodes: number of data episodes.
    :param max_steps: decisions per episode at most (an episode also ends at termination and
        at the env's time limit, ``learning.horizon_s``).
    :param repeat: ``(min, max)``: each random action is applied ``1 + r`` consecutive
        decisions, ``r ~ U{min, …, max}`` extra repetitions.
    :param seed: episode i depends on ``(seed, i)`` only.
    :param episodes_per_shard: episodes per shard file; the unit of work and of resuming (an
        interrupted run loses at most the shards in flight).
    """

    episodes: int
    max_steps: int
    repeat: tuple[int, int]
    seed: int
    episodes_per_shard: int = 16

    def __post_init__(self) -> None:
        repeat = tuple(int(r) for r in self.repeat)
        object.__setattr__(self, "repeat", repeat)
        for name in ("episodes", "max_steps", "episodes_per_shard"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer ≥ 1, got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer ≥ 0, got {self.seed!r}")
        if len(repeat) != 2 or not 0 <= repeat[0] <= repeat[1]:
            raise ValueError(f"repeat must be (min, max) with 0 ≤ min ≤ max, got {self.repeat!r}")

    @classmethod
    def from_spec(cls, learning: LearningSpec, **overrides: Any) -> GenerationConfig:
        """The task's ``learning`` section (episodes, max_steps, repeat, seed), then overrides."""
        values: dict[str, Any] = {"episodes": learning.episodes, "max_steps": learning.max_steps,
                                  "repeat": tuple(learning.repeat), "seed": learning.seed}
        unknown = set(overrides) - {f for f in cls.__dataclass_fields__}
        if unknown:
            raise TypeError(f"unknown GenerationConfig fields: {sorted(unknown)}")
        values.update(overrides)
        return cls(**values)

    @property
    def n_shards(self) -> int:
        return -(-self.episodes // self.episodes_per_shard)

    def shard_episodes(self, shard: int) -> range:
        """The episode indices of shard ``shard`` (the last shard may be shorter)."""
        if not 0 <= shard < self.n_shards:
            raise IndexError(f"shard {shard} outside 0..{self.n_shards - 1}")
        start = shard * self.episodes_per_shard
        return range(start, min(start + self.episodes_per_shard, self.episodes))

    def to_json(self) -> dict[str, Any]:
        out = asdict(self)
        out["repeat"] = list(self.repeat)
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> GenerationConfig:
        return cls(**{**data, "repeat": tuple(data["repeat"])})
