"""What a low-level controller drives towards: a mode σ' (k_σ') or a configuration q' (k_q')."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ModeTarget:
    """Switch to mode ``mode``: its constraints become soft target rows."""

    mode: int


@dataclass(frozen=True)
class ConfigTarget:
    """Drive the robot coordinates towards ``q`` (object coordinates are ignored: only
    constraints move objects; unbounded angles go the short way, ``config_error``)."""

    q: np.ndarray


Target = ModeTarget | ConfigTarget


def config_error(q: np.ndarray, target: np.ndarray, wrap: np.ndarray) -> np.ndarray:
    """q − q' (rad or m), with the entries of unbounded angles (``wrap``, bool (nq,)) taken
    the short way round, in [−π, π]: a continuous joint or a free base yaw at 3 rad reaches
    a target at −3 rad by turning 0.28 rad, not 6."""
    e = np.asarray(q, dtype=float) - target
    return np.where(wrap, e - 2 * np.pi * np.round(e / (2 * np.pi)), e)
