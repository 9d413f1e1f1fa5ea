"""Seeding and deterministic torch kernels."""

from __future__ import annotations

import base64
import contextlib
from collections.abc import Iterator
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.utils import set_random_seed


def seed_everything(seed: int) -> None:
    """Seed Python's ``random``, numpy's global RNG and torch (SB3's ``set_random_seed``)."""
    set_random_seed(seed)


@contextlib.contextmanager
def deterministic_torch(enabled: bool = True) -> Iterator[None]:
    """Run the block with ``torch.use_deterministic_algorithms(enabled)``, then restore it.

    On CPU every op used by an MLP (matmul, ELU, smooth L1, Adam, index/gather) has a
    deterministic implementation, so this never raises there; it guards against a
    nondeterministic kernel sneaking in. Bitwise reproducibility also assumes the same torch
    build and the same ``torch.get_num_threads()``.
    """
    previous = torch.are_deterministic_algorithms_enabled()
    previous_warn = torch.is_deterministic_algorithms_warn_only_enabled()
    torch.use_deterministic_algorithms(enabled)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(previous, warn_only=previous_warn)


def generator_state(rng: np.random.Generator) -> dict[str, Any]:
    """JSON-serialisable state of a numpy ``Generator`` (its bit generator's state dict)."""
    return rng.bit_generator.state


def restore_generator(state: dict[str, Any]) -> np.random.Generator:
    """A numpy ``Generator`` continuing exactly from ``state`` (from ``generator_state``)."""
    bit_generator = getattr(np.random, state["bit_generator"])()
    bit_generator.state = state
    return np.random.Generator(bit_generator)


def torch_rng_state() -> str:
    """torch's global CPU RNG state as base64 text."""
    return base64.b64encode(torch.get_rng_state().numpy().tobytes()).decode("ascii")


def restore_torch_rng(state: str) -> None:
    """Restore torch's global CPU RNG from ``torch_rng_state()``'s text."""
    raw = np.frombuffer(base64.b64decode(state), dtype=np.uint8).copy()
    torch.set_rng_state(torch.from_numpy(raw))
