"""Valid random start states for episodes: in the task's start mode (evaluation, run) or in a
uniformly chosen mode (offline data, so that every situation — a dropped part included — is
covered; paper §V-A). Collision-checked on the links' convex hulls (``sim.safety.all_pairs``)
with the task's margin."""

from __future__ import annotations

import numpy as np

from ..compiler import CompiledTask
from ..sim.random_states import StateSampler
from ..sim.safety import all_pairs
from ..sim.state import State

MAX_TRIES = 2000


class NoValidState(RuntimeError):
    """No valid state of a mode was found within ``MAX_TRIES`` projections."""


class StartSampler:
    def __init__(self, compiled: CompiledTask):
        self.compiled = compiled
        checker = all_pairs(compiled)

        def min_distance(q: np.ndarray, t: float, mode: int) -> float:
            d = checker.rows(q, np.zeros_like(q), t, mode)[0]
            return float(d.min()) if len(d) else np.inf

        self.sampler = StateSampler(compiled, min_distance=min_distance, collisions=checker)
        self.n_modes = len(compiled.graph.modes)

    def sample(self, rng: np.random.Generator, mode: int | None = None) -> State:
        """One valid state with zero velocity at t = 0; ``mode`` None: the start mode."""
        m = self.compiled.graph.start if mode is None else int(mode)
        got = self.sampler.sample(m, 1, seed=int(rng.integers(2**63)), max_tries=MAX_TRIES)
        if not got.states:
            label = self.compiled.graph.modes[m].label
            raise NoValidState(f"no valid state of mode {label!r} in {MAX_TRIES} tries")
        return got.states[0]

    def sample_any(self, rng: np.random.Generator) -> State:
        return self.sample(rng, int(rng.integers(self.n_modes)))
