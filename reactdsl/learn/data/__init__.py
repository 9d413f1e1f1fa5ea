"""Offline data for the switching policy (paper §V-A; docs/architecture.md, "Learning"):
random episodes from valid random starts in every mode, made by parallel workers (local
processes or Ray), stored as resumable ``.npz`` shards.

``config`` (``GenerationConfig``), ``episodes`` (one data episode), ``shards`` (files,
metadata, resuming, ``load_dataset``), ``executors`` (local processes, Ray), ``generate`` (the
driver). Importing this package does not import torch (the data workers import it); loading a
data set as ``Transitions`` does.
"""

from .config import GenerationConfig
from .episodes import EpisodeArrays, action_schedule, data_episode, episode_streams
from .generate import DatasetInfo, generate
from .shards import load_arrays, load_dataset, read_metadata, read_shard

__all__ = [
    "DatasetInfo",
    "EpisodeArrays",
    "GenerationConfig",
    "action_schedule",
    "data_episode",
    "episode_streams",
    "generate",
    "load_arrays",
    "load_dataset",
    "read_metadata",
    "read_shard",
]
