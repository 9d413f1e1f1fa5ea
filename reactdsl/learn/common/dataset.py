"""A fixed data set of transitions (s, a, r, s', done): the offline "replay buffer".

The paper (Section V-A) uses the generated data "as one large replay buffer without running new
episodes during training"; here it is a set of numpy arrays, moved once to torch tensors.

``dones`` must mark *termination* only (the goal set was reached: no bootstrap, y = r). A
transition cut by a time limit or by the end of a data episode is **not** terminal — its target
still bootstraps from s' — so it must have ``done = 0``. (SB3's replay buffer handles the same
distinction with ``handle_timeout_termination``.)
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import torch
from stable_baselines3.common.type_aliases import ReplayBufferSamples


@dataclass(frozen=True)
class Transitions:
    """N transitions as arrays.

    :param observations: (N, obs_dim) float32, s.
    :param actions: (N,) integer action indices a ∈ {0, …, n_actions − 1}.
    :param rewards: (N,) float32, r.
    :param next_observations: (N, obs_dim) float32, s'.
    :param dones: (N,) bool/float, 1 where s' is terminal (see the module docstring).
    """

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_observations: np.ndarray
    dones: np.ndarray

    def __post_init__(self) -> None:
        obs = np.ascontiguousarray(self.observations, dtype=np.float32)
        nxt = np.ascontiguousarray(self.next_observations, dtype=np.float32)
        act = np.ascontiguousarray(self.actions).reshape(-1)
        rew = np.ascontiguousarray(self.rewards, dtype=np.float32).reshape(-1)
        done = np.ascontiguousarray(self.dones, dtype=np.float32).reshape(-1)
        if obs.ndim != 2:
            raise ValueError(f"observations must be (N, obs_dim), got shape {obs.shape}")
        n = obs.shape[0]
        if n == 0:
            raise ValueError("the data set is empty")
        if nxt.shape != obs.shape:
            raise ValueError(f"next_observations {nxt.shape} ≠ observations {obs.shape}")
        for name, arr in (("actions", act), ("rewards", rew), ("dones", done)):
            if arr.shape != (n,):
                raise ValueError(f"{name} must have {n} entries, got shape {arr.shape}")
        if not np.issubdtype(act.dtype, np.integer):
            if not np.all(np.equal(np.mod(act, 1), 0)):
                raise ValueError("actions must be integers")
        act = act.astype(np.int64)
        if act.min() < 0:
            raise ValueError("actions must be ≥ 0")
        if not np.all((done == 0) | (done == 1)):
            raise ValueError("dones must be 0/1")
        for name, arr in (("observations", obs), ("next_observations", nxt), ("rewards", rew)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} contain non-finite values")
        object.__setattr__(self, "observations", obs)
        object.__setattr__(self, "next_observations", nxt)
        object.__setattr__(self, "actions", act)
        object.__setattr__(self, "rewards", rew)
        object.__setattr__(self, "dones", done)

    def __len__(self) -> int:
        return int(self.observations.shape[0])

    @property
    def obs_dim(self) -> int:
        return int(self.observations.shape[1])

    def fingerprint(self) -> str:
        """BLAKE2b digest of all arrays (shapes, dtypes, bytes): resume refuses other data."""
        h = hashlib.blake2b(digest_size=16)
        for arr in (self.observations, self.actions, self.rewards, self.next_observations,
                    self.dones):
            h.update(f"{arr.dtype.str}{arr.shape}".encode())
            h.update(memoryview(arr).cast("B"))
        return h.hexdigest()

    def to_torch(self, device: torch.device | str = "cpu") -> TorchTransitions:
        return TorchTransitions.from_numpy(self, device)


@dataclass(frozen=True)
class TorchTransitions:
    """The data set as torch tensors, shaped as SB3 replay samples (actions etc. (N, 1))."""

    observations: torch.Tensor
    actions: torch.Tensor
    next_observations: torch.Tensor
    dones: torch.Tensor
    rewards: torch.Tensor

    @classmethod
    def from_numpy(cls, data: Transitions, device: torch.device | str) -> TorchTransitions:
        def t(a: np.ndarray) -> torch.Tensor:
            return torch.as_tensor(a, device=device)

        return cls(
            observations=t(data.observations),
            actions=t(data.actions).reshape(-1, 1),
            next_observations=t(data.next_observations),
            dones=t(data.dones).reshape(-1, 1),
            rewards=t(data.rewards).reshape(-1, 1),
        )

    def __len__(self) -> int:
        return int(self.observations.shape[0])

    def batch(self, indices: torch.Tensor) -> ReplayBufferSamples:
        """The transitions at ``indices`` as SB3 ``ReplayBufferSamples`` (``discounts=None``)."""
        return ReplayBufferSamples(
            observations=self.observations[indices],
            actions=self.actions[indices],
            next_observations=self.next_observations[indices],
            dones=self.dones[indices],
            rewards=self.rewards[indices],
        )

    def minibatches(
        self, batch_size: int, rng: np.random.Generator, drop_last: bool = False
    ) -> Iterator[ReplayBufferSamples]:
        """One epoch: a permutation drawn from ``rng``, cut into batches of ``batch_size``.

        Every transition appears exactly once per epoch; the last batch is smaller unless
        ``drop_last``.
        """
        n = len(self)
        order = torch.as_tensor(rng.permutation(n), device=self.observations.device)
        stop = n - n % batch_size if drop_last else n
        for start in range(0, stop, batch_size):
            yield self.batch(order[start : start + batch_size])
