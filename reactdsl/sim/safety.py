"""The paper's safety claim as a measurement: any sequence of controllers keeps the current
mode's hard constraints and the collision margin.

``random_switching`` runs one episode from a valid state: every ``period`` seconds it picks a
random action (a mode-switch controller k_σ' for any mode, or a random-target controller k_q')
and measures, at every step, the largest violation of the tracked mode's position rows
(|f| of equalities, f⁺ of inequalities), of the joint position limits, and the smallest
distance over all body pairs the mode checks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiler import CompiledTask
from ..control.collision import CollisionRows
from ..control.controller import Controller
from ..control.targets import ConfigTarget, ModeTarget, Target
from .simulator import Simulator
from .state import State


@dataclass
class SafetyReport:
    steps: int
    max_violation: float
    """Largest hard-constraint violation of the tracked mode (m or rad)."""
    max_limit_violation: float
    min_distance: float
    """Smallest distance over the mode's checked pairs (m); inf when none."""
    braked: int
    relaxed: int
    clipped: int
    switches: int
    finite: bool
    closest: str = ""
    """Geometry pair of ``min_distance`` ('a – b'), at the mode's time (t, s)."""


def random_targets(compiled: CompiledTask, n: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``n`` random configurations inside the robot limits (continuous joints in [−π, π])."""
    coords = compiled.world.coordinates
    lo = np.array([c.lower if c.bounded else -np.pi for c in coords])
    hi = np.array([c.upper if c.bounded else np.pi for c in coords])
    return [rng.uniform(lo, hi) for _ in range(n)]


def all_pairs(compiled: CompiledTask) -> CollisionRows:
    """Distances of every checked pair, whatever their distance (for checking, not control).

    Measured on the links' convex hulls, the geometry itself, not on the fitted capsules
    the controller keeps clear (those contain the hulls, so the controller is conservative)."""
    return CollisionRows(compiled.world, compiled.collisions, compiled.graph,
                         compiled.task.collision.margin, 1e9, link_shapes="hull")


def violation(sim: Simulator) -> tuple[float, float]:
    """(mode rows violation, joint limit violation) at the simulator's state."""
    s = sim.state
    f = sim.controller.evaluate(s.mode, s.q, s.qd, s.t)[0].ravel()
    eq = sim.controller.rows.position[s.mode].equality
    worst = max(np.abs(f[eq]).max(initial=0.0), f[~eq].max(initial=0.0))
    b = sim.controller.bounds
    lim = np.where(b.bounded, np.maximum(s.q - b.upper, b.lower - s.q), 0.0).max(initial=0.0)
    return float(worst), float(max(lim, 0.0))


def random_switching(compiled: CompiledTask, controller: Controller, state: State,
                     rng: np.random.Generator, *, switches: int = 20, period: float = 1.0,
                     checker: CollisionRows | None = None) -> SafetyReport:
    sim = Simulator(compiled, controller, state.copy())
    n_modes = len(compiled.graph.modes)
    targets: list[Target] = [ModeTarget(k) for k in range(n_modes)]
    targets += [ConfigTarget(q) for q in random_targets(
        compiled, compiled.task.controller.random_targets, rng)]
    steps_per = max(1, round(period / sim.dt))
    worst = lim = 0.0
    min_d = np.inf
    closest = ""
    finite = True
    for _ in range(switches):
        target = targets[rng.integers(len(targets))]
        for _ in range(steps_per):
            sim.step(target)
            finite &= bool(np.all(np.isfinite(sim.state.q)) and np.all(np.isfinite(sim.state.qd)))
            v, lv = violation(sim)
            worst, lim = max(worst, v), max(lim, lv)
            if checker is not None:
                d = checker.rows(sim.state.q, sim.state.qd, sim.state.t, sim.state.mode)[0]
                if len(d) and d.min() < min_d:
                    min_d = float(d.min())
                    a, b = checker.row_names()[int(np.argmin(d))]
                    closest = f"{a} – {b} ({compiled.graph.modes[sim.state.mode].label}, " \
                              f"t = {sim.state.t:.2f} s)"
    e = sim.events
    return SafetyReport(e.steps, worst, lim, min_d, e.braked, e.relaxed, e.clipped, len(e.switches),
                        finite, closest)


def spread_states(compiled: CompiledTask, checker: CollisionRows, n: int) -> list[State]:
    """``n`` valid random states spread over every mode (interleaved, so a short run still
    visits each mode), collision-checked with ``checker``."""
    from .random_states import StateSampler

    def mind(q, t, mode):
        d = checker.rows(q, np.zeros_like(q), t, mode)[0]
        return float(d.min()) if len(d) else np.inf

    sampler = StateSampler(compiled, min_distance=mind)
    per_mode = -(-n // len(compiled.graph.modes))
    by_mode: dict[int, list[State]] = {}
    for m in compiled.graph.modes:
        by_mode[m.index] = sampler.sample(m.index, per_mode, seed=m.index, max_tries=200).states
    out: list[State] = []
    for k in range(per_mode):
        out += [v[k] for v in by_mode.values() if k < len(v)]
    return out[:n]
