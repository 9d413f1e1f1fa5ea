"""One offline data episode (paper §V-A): a valid random start, random repeated actions.

Episode i of a data set with seed s:

1. its random numbers come from ``SeedSequence([s, DATA_STREAM, i])``, split into a *start*
   stream and an *action* stream, so the episode depends on (s, i) only — not on which worker
   runs it, nor on what that worker ran before;
2. start: ``env.reset(seed=…)`` with a seed drawn from the start stream; the env
   (``starts="any"``) picks a mode uniformly and a valid random state in it. A start that is
   already in the goal set is drawn again (from the same stream): there every action
   terminates at once without moving, so its transition would say nothing;
3. actions: the schedule ``action_schedule`` — a uniformly random action a, applied
   ``1 + r`` consecutive decisions with ``r ~ U{repeat_min, …, repeat_max}``, then the next.
   With an action mask (``env.action_mask``) the schedule is ``masked_schedule``: each run
   draws u ~ U[0, 1) and takes the ⌊u·n⌋-th of the n actions its mode allows, picked again
   (with the same u) whenever a switch makes the held action disallowed;
4. every decision is one transition (s, a, r, s', done) with the env's reward (−1) and
   ``done = terminated`` (goal set reached); the episode ends at termination, at truncation
   (the env's time limit; ``done = 0`` there, see ``learn.common.dataset``) or after
   ``max_steps`` decisions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...env import TaskEnv
from .config import GenerationConfig

DATA_STREAM = 0xDA7A
"""Tag in the seed sequence of data episodes, so that their random numbers differ from
other users of the same task seed (e.g. the random targets, ``[seed, 0x7A2]``)."""

MAX_START_TRIES = 1000
"""Start draws per episode before giving up (only starts in the goal set are redrawn)."""


@dataclass(frozen=True)
class EpisodeArrays:
    """The transitions of one or more consecutive episodes, in order.

    :param observations: (N, obs_dim) float32, s.
    :param actions: (N,) int64, a.
    :param rewards: (N,) float32, r (−1 per decision).
    :param next_observations: (N, obs_dim) float32, s'.
    :param dones: (N,) bool, s' is in the goal set (termination; never truncation).
    :param episodes: (N,) int64, the data-set index of each transition's episode.
    """

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_observations: np.ndarray
    dones: np.ndarray
    episodes: np.ndarray

    FIELDS = ("observations", "actions", "rewards", "next_observations", "dones", "episodes")
    DTYPES = {"observations": np.float32, "actions": np.int64, "rewards": np.float32,
              "next_observations": np.float32, "dones": np.bool_, "episodes": np.int64}

    def __post_init__(self) -> None:
        for name in self.FIELDS:
            arr = np.ascontiguousarray(getattr(self, name), dtype=self.DTYPES[name])
            object.__setattr__(self, name, arr)
        n = len(self.actions)
        if self.observations.ndim != 2 or self.observations.shape[0] != n:
            raise ValueError(f"observations must be ({n}, obs_dim), "
                             f"got {self.observations.shape}")
        if self.next_observations.shape != self.observations.shape:
            raise ValueError(f"next_observations {self.next_observations.shape} ≠ "
                             f"observations {self.observations.shape}")
        for name in ("actions", "rewards", "dones", "episodes"):
            if getattr(self, name).shape != (n,):
                raise ValueError(f"{name} must have shape ({n},), "
                                 f"got {getattr(self, name).shape}")

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def terminal(self) -> int:
        """Number of terminal transitions."""
        return int(self.dones.sum())

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in self.FIELDS}

    @classmethod
    def concatenate(cls, parts: Sequence[EpisodeArrays]) -> EpisodeArrays:
        if not parts:
            raise ValueError("nothing to concatenate")
        return cls(**{name: np.concatenate([getattr(p, name) for p in parts])
                      for name in cls.FIELDS})


def episode_streams(seed: int, index: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The (start, action) random streams of episode ``index`` of a data set with ``seed``."""
    start, action = np.random.SeedSequence([seed, DATA_STREAM, index]).spawn(2)
    return np.random.default_rng(start), np.random.default_rng(action)


def action_schedule(rng: np.random.Generator, n_actions: int, repeat: tuple[int, int],
                    steps: int) -> np.ndarray:
    """(steps,) int64: uniform random actions, each held for ``1 + U{repeat}`` decisions.

    The schedule is drawn for all ``steps`` decisions up front, so the random numbers used do
    not depend on when the episode ends; the last run is cut at ``steps``.
    """
    lo, hi = repeat
    out = np.empty(steps, dtype=np.int64)
    k = 0
    while k < steps:
        action = rng.integers(n_actions)
        run = 1 + int(rng.integers(lo, hi + 1))
        out[k:k + run] = action
        k += run
    return out


def masked_schedule(rng: np.random.Generator, repeat: tuple[int, int], steps: int
                    ) -> tuple[np.ndarray, np.ndarray]:
    """``(u, starts)``, each (steps,): the run's u ~ U[0, 1) at every decision, and whether
    a run starts there. Runs are ``1 + U{repeat}`` decisions, drawn up front as in
    ``action_schedule``; the action itself depends on the mode met (``data_episode``)."""
    lo, hi = repeat
    u = np.empty(steps)
    starts = np.zeros(steps, dtype=bool)
    k = 0
    while k < steps:
        pick = rng.random()
        run = 1 + int(rng.integers(lo, hi + 1))
        u[k:k + run] = pick
        starts[k] = True
        k += run
    return u, starts


def data_episode(env: TaskEnv, index: int, config: GenerationConfig) -> EpisodeArrays:
    """Episode ``index`` of the data set ``config`` in ``env`` (``starts="any"``)."""
    if env.starts != "any":
        raise ValueError("data episodes start in any mode: build the env with starts='any'")
    start_rng, action_rng = episode_streams(config.seed, index)
    for _ in range(MAX_START_TRIES):
        obs, info = env.reset(seed=int(start_rng.integers(2**63)))
        if not info["is_success"]:
            break
    else:
        raise RuntimeError(f"episode {index}: {MAX_START_TRIES} random starts were all in the "
                           "goal set")
    if env.actions.mask is None:
        schedule = action_schedule(action_rng, int(env.action_space.n), config.repeat,
                                   config.max_steps)
        picks = None
    else:
        schedule = np.zeros(config.max_steps, dtype=np.int64)
        picks, starts = masked_schedule(action_rng, config.repeat, config.max_steps)
    obs_list, next_list, rewards, dones = [], [], [], []
    for k in range(config.max_steps):
        if picks is not None:
            allowed = env.actions.allowed_in(env.state.mode)
            held = schedule[k - 1] if k else -1
            schedule[k] = held if not starts[k] and held in allowed else \
                allowed[int(picks[k] * len(allowed))]
        action = schedule[k]
        next_obs, reward, terminated, truncated, _ = env.step(action)
        obs_list.append(obs)
        next_list.append(next_obs)
        rewards.append(reward)
        dones.append(terminated)
        obs = next_obs
        if terminated or truncated:
            break
    n = len(dones)
    return EpisodeArrays(observations=np.stack(obs_list), actions=schedule[:n],
                         rewards=np.asarray(rewards), next_observations=np.stack(next_list),
                         dones=np.asarray(dones), episodes=np.full(n, index))
