"""Which actions can do anything from the tracked mode: the ``reachable`` action mask.

The paper's action set offers every controller in every state (§IV-B). A mode-switch
controller k_σ' from a mode σ whose neighbours do not include σ' can never switch the tracked
mode (the simulator switches only along the mode graph's transitions), so such an action is
only a motion that pulls towards constraints the current mode forbids. With many modes those
actions are most of the set; measured on delta with the ``bench`` preset, 95.6 % of the
greedy decisions were such switches and the policy never left its start mode.

The mask keeps, in mode σ,

    A(σ) = {k_σ} ∪ {k_σ' : σ' a neighbour of σ} ∪ {every k_q'}

(k_σ drives to constraints that already hold: it holds the mode, a "wait"). Training
masks the data's random actions and the max of the double-Q target; at run time the argmax
and the roll-out candidates are taken over A(σ) only. σ is read from the observation's
one-hot tail (``observation.ObservationMap``: its last |Σ| entries), so the mask needs
nothing but the observation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ReactdslError

MASKS = ("none", "reachable")
"""``learning.action_mask`` values: ``none`` is the paper's action set."""


class ActionMaskError(ReactdslError, ValueError):
    """A stored mask does not fit its action set."""


@dataclass(frozen=True, eq=False)
class ActionMask:
    """``allowed[σ, a]``: action a can act from tracked mode σ."""

    allowed: np.ndarray
    """(|Σ|, |Σ| + N_r) bool."""

    def __post_init__(self) -> None:
        a = np.asarray(self.allowed, dtype=bool)
        if a.ndim != 2 or a.shape[1] < a.shape[0]:
            raise ActionMaskError(f"a mask is (modes, actions) with actions ≥ modes, got "
                                  f"shape {a.shape}")
        if not a.any(axis=1).all():
            raise ActionMaskError("every mode needs at least one allowed action")
        a.setflags(write=False)
        object.__setattr__(self, "allowed", a)

    @classmethod
    def reachable(cls, neighbours: list[list[int]], n_random: int) -> ActionMask:
        """A(σ) above, from each mode's neighbour list (``ModeGraph.neighbours``)."""
        n = len(neighbours)
        allowed = np.zeros((n, n + n_random), dtype=bool)
        allowed[:, n:] = True
        for mode, nbrs in enumerate(neighbours):
            allowed[mode, mode] = True
            allowed[mode, list(nbrs)] = True
        return cls(allowed)

    @property
    def n_modes(self) -> int:
        return int(self.allowed.shape[0])

    @property
    def n_actions(self) -> int:
        return int(self.allowed.shape[1])

    def modes_of(self, obs: np.ndarray) -> np.ndarray:
        """The tracked mode of each observation (argmax of the one-hot tail)."""
        obs = np.asarray(obs)
        return np.argmax(obs[..., -self.n_modes:], axis=-1)

    def of_obs(self, obs: np.ndarray) -> np.ndarray:
        """(n_actions,) or (B, n_actions) bool: the allowed actions of ``obs``."""
        return self.allowed[self.modes_of(obs)]

    def apply(self, q: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """Q with −inf where the action is not allowed (same shape as ``q``)."""
        return np.where(self.of_obs(obs), q, -np.inf)

    def to_json(self) -> dict:
        """The mode-switch actions each mode allows (random targets are always allowed)."""
        n = self.n_modes
        return {"kind": "reachable",
                "switches": [np.flatnonzero(row[:n]).tolist() for row in self.allowed]}

    @classmethod
    def from_json(cls, data: object, n_modes: int, n_actions: int) -> ActionMask:
        if not isinstance(data, dict) or data.get("kind") != "reachable":
            raise ActionMaskError("mask: expected {'kind': 'reachable', 'switches': [...]}")
        switches = data.get("switches")
        if not isinstance(switches, list) or len(switches) != n_modes:
            raise ActionMaskError(f"mask.switches: expected one list per mode ({n_modes})")
        allowed = np.zeros((n_modes, n_actions), dtype=bool)
        allowed[:, n_modes:] = True
        for mode, row in enumerate(switches):
            if not isinstance(row, list) or not all(
                    isinstance(a, int) and not isinstance(a, bool) and 0 <= a < n_modes
                    for a in row):
                raise ActionMaskError(f"mask.switches[{mode}]: expected mode indices "
                                      f"0..{n_modes - 1}")
            allowed[mode, row] = True
        return cls(allowed)
