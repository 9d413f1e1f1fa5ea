"""Residual dueling Q-network (paper Section V-A) as an SB3 ``QNetwork``/``DQNPolicy``.

Architecture (every Dense has an ELU activation, as in the paper's "dense layer with 64 units
followed by six ResNet blocks, each with two 64 unit dense layers and ELU activations"):

    h₀ = ELU(W₀ s + b₀)                                        Dense(width)
    h_k = h_{k−1} + ELU(W_{k,2} ELU(W_{k,1} h_{k−1} + b_{k,1}) + b_{k,2}),  k = 1…blocks
    V(s)    = w_Vᵀ h + b_V                                      value head, 1 output
    A(s, ·) = W_A h + b_A                                       advantage head, |A| outputs
    Q(s, a) = V(s) + A(s, a) − (1/|A|) Σ_a' A(s, a')            dueling aggregation [28]

so 1 + 2·blocks hidden Dense layers (13 for the defaults 64 × 6) plus the two linear heads.
Subtracting the mean advantage makes V and A identifiable (Q is unchanged if a constant moves
from A to V otherwise) and is the variant Wang et al. use in practice.
"""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import Schedule
from stable_baselines3.dqn.policies import DQNPolicy, QNetwork
from torch import nn


def dueling_aggregate(value: torch.Tensor, advantage: torch.Tensor) -> torch.Tensor:
    """Q = V + A − mean_a A.

    :param value: (B, 1) state values V(s).
    :param advantage: (B, |A|) advantages A(s, a).
    :return: (B, |A|) Q-values.
    """
    return value + advantage - advantage.mean(dim=1, keepdim=True)


class ResidualBlock(nn.Module):
    """x ↦ x + f(x), f(x) = act(W₂ act(W₁ x + b₁) + b₂) with two Dense(width) layers."""

    def __init__(self, width: int, activation_fn: type[nn.Module] = nn.ELU) -> None:
        super().__init__()
        self.f = nn.Sequential(
            nn.Linear(width, width), activation_fn(), nn.Linear(width, width), activation_fn()
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.f(x)


class DuelingHead(nn.Module):
    """Linear value and advantage streams on shared features, combined by ``dueling_aggregate``."""

    def __init__(self, width: int, n_actions: int) -> None:
        super().__init__()
        self.value = nn.Linear(width, 1)
        self.advantage = nn.Linear(width, n_actions)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return dueling_aggregate(self.value(h), self.advantage(h))


class ResidualDuelingNet(nn.Module):
    """Dense(width) + ``blocks`` residual blocks (the trunk), then the dueling head."""

    def __init__(
        self,
        in_dim: int,
        n_actions: int,
        width: int = 64,
        blocks: int = 6,
        activation_fn: type[nn.Module] = nn.ELU,
    ) -> None:
        super().__init__()
        self.trunk = nn.Sequential(
            nn.Linear(in_dim, width),
            activation_fn(),
            *(ResidualBlock(width, activation_fn) for _ in range(blocks)),
        )
        self.head = DuelingHead(width, n_actions)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.trunk(x))

    def hidden_dense_layers(self) -> list[nn.Linear]:
        """The trunk's Dense layers (1 + 2·blocks), not counting the heads."""
        return [m for m in self.trunk.modules() if isinstance(m, nn.Linear)]


class DuelingQNetwork(QNetwork):
    """SB3 ``QNetwork`` whose ``q_net`` is a ``ResidualDuelingNet``.

    ``forward``/``_predict`` (greedy argmax) are SB3's: ``q_net(extract_features(obs))``.

    :param width: units of every hidden Dense layer.
    :param blocks: number of residual blocks.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Discrete,
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        width: int = 64,
        blocks: int = 6,
        activation_fn: type[nn.Module] = nn.ELU,
        normalize_images: bool = True,
    ) -> None:
        # SB3 builds a plain MLP from ``net_arch``; an empty one is a single Linear layer that
        # is replaced right away (its construction consumes torch RNG draws; seeded, so harmless).
        super().__init__(
            observation_space,
            action_space,
            features_extractor=features_extractor,
            features_dim=features_dim,
            net_arch=[],
            activation_fn=activation_fn,
            normalize_images=normalize_images,
        )
        self.width = width
        self.blocks = blocks
        self.q_net = ResidualDuelingNet(
            features_dim, int(action_space.n), width, blocks, activation_fn
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.pop("net_arch", None)
        data.update(width=self.width, blocks=self.blocks)
        return data


class DuelingDQNPolicy(DQNPolicy):
    """SB3 ``DQNPolicy`` whose online and target networks are ``DuelingQNetwork``s.

    Use as ``DoubleDQN(DuelingDQNPolicy, env, policy_kwargs=dict(width=64, blocks=6))``.
    ``net_arch`` is not used (the architecture is fixed by ``width``/``blocks``).
    """

    q_net: DuelingQNetwork
    q_net_target: DuelingQNetwork

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Discrete,
        lr_schedule: Schedule,
        width: int = 64,
        blocks: int = 6,
        activation_fn: type[nn.Module] = nn.ELU,
        **kwargs: Any,
    ) -> None:
        if kwargs.pop("net_arch", None) is not None:
            raise TypeError("DuelingDQNPolicy takes width/blocks, not net_arch")
        if width < 1 or blocks < 0:
            raise ValueError(f"need width ≥ 1 and blocks ≥ 0 (got {width}, {blocks})")
        # Read by make_q_net(), which DQNPolicy.__init__ calls (via _build) for both networks.
        self.width = width
        self.blocks = blocks
        super().__init__(
            observation_space, action_space, lr_schedule, net_arch=[],
            activation_fn=activation_fn, **kwargs,
        )

    def make_q_net(self) -> DuelingQNetwork:
        # Separate features extractor per network, as SB3 does.
        net_args = self._update_features_extractor(self.net_args, features_extractor=None)
        net_args.pop("net_arch", None)
        return DuelingQNetwork(**net_args, width=self.width, blocks=self.blocks).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.pop("net_arch", None)
        data.update(width=self.width, blocks=self.blocks)
        return data
