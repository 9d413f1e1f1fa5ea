"""Algorithm-independent pieces of the learning core (cf. ``stable_baselines3.common``)."""

from .callbacks import EpochCallback, EpochStats
from .dataset import Transitions
from .determinism import deterministic_torch, seed_everything
from .logging import make_logger, tensorboard_available
from .spaces_env import SpacesOnlyEnv

__all__ = [
    "EpochCallback",
    "EpochStats",
    "SpacesOnlyEnv",
    "Transitions",
    "deterministic_torch",
    "make_logger",
    "seed_everything",
    "tensorboard_available",
]
