"""The paper's safety claim (docs/results.md, "Safety protocol"): random controller switches
from random valid states keep
the current mode's hard constraints and the collision margin.

Protocol: valid random states of every mode (``StateSampler``, checked distance ≥ margin),
random switches at 1 Hz (``random_switching``); measured at every step: the tracked mode's
position rows, the joint limits, the smallest distance over the mode's checked pairs.

Default run: a reduced protocol (a few states × 5 switches per task). With
``REACTDSL_FULL_SAFETY=1``: 50 states × 20 switches for every task.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from reactdsl.control.controller import Controller
from reactdsl.sim.safety import all_pairs, random_switching, spread_states

FULL = os.environ.get("REACTDSL_FULL_SAFETY") == "1"
TOL = 1e-3

# (states, switches) per task in the default run; the full protocol is 50 × 20.
REDUCED = {"lever": (6, 5), "dual": (5, 5), "pr2": (5, 5), "delta": (4, 5)}
TASKS = ["lever", "dual", "pr2", "delta"] if FULL else list(REDUCED)
# Modes whose hard rows the controllers cannot keep yet: none exempt. With the full protocol
# (REACTDSL_FULL_SAFETY=1) lever, delta and dual pass; pr2 does not yet (docs/results.md:
# 2 of 50 episodes overshoot the camera's pointing cone by up to 2.4e-3).
HARD_ROWS_EXEMPT: dict[str, set[int]] = {}


@pytest.mark.parametrize("task", TASKS)
def test_random_switching_keeps_hard_rows_and_margin(compiled, task: str) -> None:
    c = compiled(task)
    n, switches = (50, 20) if FULL else REDUCED[task]
    ctl = Controller(c)
    checker = all_pairs(c)
    states = spread_states(c, checker, n)
    assert states, "no valid random state"
    rng = np.random.default_rng(0)
    margin = c.task.collision.margin
    exempt = HARD_ROWS_EXEMPT.get(task, set())
    for k in range(n):
        state = states[k % len(states)]
        ctl.observer.reset()
        r = random_switching(c, ctl, state, rng, switches=switches, checker=checker)
        where = f"{task} state {k} (mode {state.mode}): {r}"
        assert r.finite, where
        assert r.min_distance >= margin - TOL, where
        assert r.max_limit_violation <= TOL, where
        if state.mode not in exempt:
            assert r.max_violation <= TOL, where
