"""The policy's action set (paper §IV-B): every mode-switch controller, then N_r random-target
controllers.

Action a < |Σ| is k_σ' with σ' = mode a (drive towards mode a's constraints; the tracked mode
switches once they hold and mode a is a neighbour). Action |Σ| + i is k_q' with the i-th random
configuration q'_i, drawn once from ``seed`` and stored with a trained policy, so the same
actions exist at run time. k_q' only pulls the robot coordinates towards q'_i; the hard rows of
the current mode and the collision rows keep the motion safe, so a target need not be valid.

The targets are uniform inside the coordinate limits (continuous joints in [−π, π]), as in
the paper (its targets "need not be valid"). They are what gets an arm out of the local minima
of the mode-switch controllers: measured on the lever, the scripted
grasp → open alone reached the goal from 4 of 20 random starts, while 6 of 20 uniform targets,
each followed by grasp → open, reached it from each of the 7 starts tried. Valid random states
as targets were tried and were no better (none of 4 such targets helped).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiler import CompiledTask
from ..control.targets import ConfigTarget, ModeTarget, Target
from ..sim.safety import random_targets
from .action_mask import MASKS, ActionMask


@dataclass(frozen=True)
class ActionSet:
    """Mode labels and random targets; ``target(a)`` is the controller of action a."""

    modes: tuple[str, ...]
    """Label of each mode, in mode-index order (action a < |Σ| switches to mode a)."""
    configs: np.ndarray
    """(N_r, nq) random target configurations q'_i (rad or m)."""
    mask: ActionMask | None = None
    """The actions each tracked mode allows (``action_mask``); None: all, as in the paper."""

    @classmethod
    def from_task(cls, compiled: CompiledTask, seed: int, n_random: int | None = None,
                  mask: str | None = None) -> ActionSet:
        """``mask``: ``none`` or ``reachable`` (``action_mask``); None: the task's
        ``learning.action_mask``."""
        n = compiled.task.controller.random_targets if n_random is None else n_random
        kind = compiled.task.learning.action_mask if mask is None else mask
        if kind not in MASKS:
            raise ValueError(f"unknown action mask {kind!r}; expected one of {', '.join(MASKS)}")
        configs = random_targets(compiled, n, np.random.default_rng([seed, 0x7A2]))
        graph = compiled.graph
        allowed = (ActionMask.reachable([graph.neighbours(m.index) for m in graph.modes], n)
                   if kind == "reachable" else None)
        return cls(tuple(m.label for m in graph.modes),
                   np.array(configs, dtype=float).reshape(n, compiled.world.nq), allowed)

    @property
    def n_modes(self) -> int:
        return len(self.modes)

    def __len__(self) -> int:
        return self.n_modes + len(self.configs)

    def target(self, action: int) -> Target:
        a = int(action)
        if not 0 <= a < len(self):
            raise IndexError(f"action {a} outside 0..{len(self) - 1}")
        if a < self.n_modes:
            return ModeTarget(a)
        return ConfigTarget(self.configs[a - self.n_modes])

    def label(self, action: int) -> str:
        a = int(action)
        return f"to {self.modes[a]}" if a < self.n_modes else f"to q'{a - self.n_modes}"

    def allowed_in(self, mode: int) -> np.ndarray:
        """The indices of the actions allowed from tracked mode ``mode``."""
        if self.mask is None:
            return np.arange(len(self))
        return np.flatnonzero(self.mask.allowed[mode])

    def to_json(self) -> dict:
        out = {"modes": list(self.modes), "configs": self.configs.tolist()}
        # keys only where they say something: data identities of older sets stay as they were
        if self.mask is not None:
            out["mask"] = self.mask.to_json()
        # the width of an empty target list
        return out if len(self.configs) else out | {"coordinates": int(self.configs.shape[1])}

    @classmethod
    def from_json(cls, data: dict) -> ActionSet:
        configs = np.asarray(data["configs"], dtype=float)
        # ``random_targets: 0`` stores [], whose width only "coordinates" gives
        width = int(data.get("coordinates", -1)) if not len(configs) else -1
        modes = tuple(data["modes"])
        mask = (ActionMask.from_json(data["mask"], len(modes), len(modes) + len(configs))
                if "mask" in data else None)
        return cls(modes, configs.reshape(len(configs), width), mask)

