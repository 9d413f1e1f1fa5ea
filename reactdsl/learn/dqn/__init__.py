"""Dueling double DQN on Stable-Baselines3, trained offline (cf. ``stable_baselines3.dqn``)."""

from .double_dqn import DoubleDQN, GradientStep, double_q_target
from .network import (
    DuelingDQNPolicy,
    DuelingHead,
    DuelingQNetwork,
    ResidualBlock,
    ResidualDuelingNet,
    dueling_aggregate,
)
from .offline import (
    OfflineConfig,
    OfflineResult,
    load_checkpoint,
    make_model,
    read_state,
    train_offline,
    update_target,
)

__all__ = [
    "DoubleDQN",
    "DuelingDQNPolicy",
    "DuelingHead",
    "DuelingQNetwork",
    "GradientStep",
    "OfflineConfig",
    "OfflineResult",
    "ResidualBlock",
    "ResidualDuelingNet",
    "double_q_target",
    "dueling_aggregate",
    "load_checkpoint",
    "make_model",
    "read_state",
    "train_offline",
    "update_target",
]
