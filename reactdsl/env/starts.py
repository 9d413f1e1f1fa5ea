"""Valid random start states for episodes: in the task's start mode (evaluation, run) or in a
uniformly chosen mode (offline data, so that every situation — a dropped part included — is
covered; paper §V-A). Collision-checked on the links' convex hulls (``sim.safety.all_pairs``)
with the task's margin, and on the controller's own model (the fitted capsules, which
contain the hulls): a state where two of its shapes overlap is refused too. The controller
would start with collision rows it cannot meet (measured: 1 of 30 dual starts, the right
hand's capsule 11 mm into a wall whose hull distance was above the margin)."""

from __future__ import annotations

from collections import Counter

import numpy as np

from ..compiler import CompiledTask
from ..control.collision import CollisionRows
from ..errors import ReactdslError
from ..sim.random_states import StateSampler
from ..sim.safety import all_pairs
from ..sim.state import State

MAX_TRIES = 2000
PROBE_TRIES = 200
"""Tries after which ``sample_any`` takes a mode for one without valid states."""


class NoValidState(ReactdslError, RuntimeError):
    """No valid state of a mode was found within ``MAX_TRIES`` projections."""


class StartSampler:
    def __init__(self, compiled: CompiledTask):
        self.compiled = compiled
        checker = all_pairs(compiled)
        owner = compiled.world.geometry_owner
        margin = compiled.task.collision.margin
        # the controller's model, rows only for pairs that overlap (d < 0 < margin)
        model = CollisionRows(compiled.world, compiled.collisions, compiled.graph, -1e-3,
                              0.0)
        # body pairs below the margin in the candidates of the mode being sampled: what a
        # NoValidState names (the candidates reaching this met the constraints and limits)
        self._tally: Counter[tuple[str, str]] = Counter()
        self._feasible = 0
        self._mode = -1

        def min_distance(q: np.ndarray, t: float, mode: int) -> float:
            d = checker.rows(q, np.zeros_like(q), t, mode)[0]
            if not len(d):
                return np.inf
            dmin, names = float(d.min()), checker.row_names()
            if dmin >= margin:
                overlap = model.rows(q, np.zeros_like(q), t, mode)[0]
                if len(overlap):
                    d, names, dmin = overlap, model.row_names(), float(overlap.min())
            if mode == self._mode:
                self._feasible += 1
                if dmin < margin:
                    self._tally.update({tuple(sorted((owner.get(a, a), owner.get(b, b))))
                                        for (a, b), dk in zip(names, d, strict=True)
                                        if dk < margin})
            return dmin

        self.sampler = StateSampler(compiled, min_distance=min_distance, collisions=checker)
        self.n_modes = len(compiled.graph.modes)
        self._probed: dict[int, bool] = {}

    def sample(self, rng: np.random.Generator, mode: int | None = None) -> State:
        """One valid state with zero velocity at t = 0; ``mode`` None: the start mode."""
        m = self.compiled.graph.start if mode is None else int(mode)
        self._tally.clear()
        self._feasible, self._mode = 0, m
        try:
            got = self.sampler.sample(m, 1, seed=int(rng.integers(2**63)), max_tries=MAX_TRIES)
        finally:
            self._mode = -1
        if not got.states:
            label = self.compiled.graph.modes[m].label
            raise NoValidState(f"no valid state of mode {label!r} in {MAX_TRIES} tries: "
                               + self._why())
        return got.states[0]

    def _why(self) -> str:
        """The colliding pairs of the last failed ``sample``, most frequent first."""
        if not self._feasible:
            return ("no candidate met the mode's constraints and limits (a placement, grasp "
                    "or loop that cannot hold)")
        top = ", ".join(f"{a} x {b} ({n}/{self._feasible})"
                        for (a, b), n in self._tally.most_common(3))
        return (f"{self._feasible} candidates met the constraints and limits (a repaired one "
                f"counts twice), and these pairs "
                f"were below the {self.compiled.task.collision.margin} m margin most often: "
                f"{top}; 'reactdsl check' reports every mode")

    def sample_any(self, rng: np.random.Generator) -> State:
        """A valid state of a uniformly random mode among those with valid states.

        Some modes of the graph have none (pr2: a grasp on the lever or the valve behind the
        closed door): a mode is skipped when a probe, ``PROBE_TRIES`` tries at seed 0, finds
        no state. The probe's outcome depends on the mode alone, so the draws do not depend on
        what this sampler drew before (data shards stay reproducible in any worker)."""
        for _ in range(100 * self.n_modes):
            m = int(rng.integers(self.n_modes))
            if self.has_states(m):
                return self.sample(rng, m)
        raise NoValidState("no mode has a valid state")

    def has_states(self, mode: int) -> bool:
        if mode not in self._probed:
            got = self.sampler.sample(mode, 1, seed=0, max_tries=PROBE_TRIES)
            self._probed[mode] = bool(got.states)
        return self._probed[mode]
