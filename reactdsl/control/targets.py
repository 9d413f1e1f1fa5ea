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
    constraints move objects)."""

    q: np.ndarray


Target = ModeTarget | ConfigTarget
