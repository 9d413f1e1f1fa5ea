"""A scripted controller sequence solves the lever task in simulation (the solvability proof)."""

from __future__ import annotations

import numpy as np

from reactdsl.control.controller import Controller
from reactdsl.control.targets import ModeTarget
from reactdsl.graph.checks import nominal_start
from reactdsl.sim.simulator import Simulator
from reactdsl.sim.state import State


def _run_script(compiled, script: list[int], seconds: float = 8.0) -> Simulator:
    ctl = Controller(compiled, solver="piqp")
    q0 = nominal_start(compiled.symbols)
    sim = Simulator(compiled, ctl, State(q0, np.zeros(compiled.world.nq), 0.0,
                                         compiled.graph.start))
    for target in script:
        for _ in range(int(seconds / sim.dt)):
            sim.step(ModeTarget(target))
            assert np.all(np.isfinite(sim.state.q)) and np.all(np.isfinite(sim.state.qd))
            if sim.state.mode == target:
                break
    return sim


def test_lever_grasp_open_release(compiled) -> None:
    c = compiled("lever")
    labels = {m.label: m.index for m in c.graph.modes}
    grasp, opened = labels["lever=arm_hand-lever_grip"], labels["lever=open"]
    sim = _run_script(c, [grasp, opened])
    assert sim.state.mode in c.graph.goal
    assert [s[1:] for s in sim.events.switches] == [(c.graph.start, grasp), (grasp, opened)]
    assert sim.events.clipped == 0
    assert sim.state.t < 10.0
    lever = c.world.index("lever")
    assert abs(sim.state.q[lever] - 0.6) < 1e-3


def test_switch_to_a_non_neighbour_never_happens(compiled) -> None:
    c = compiled("lever")
    opened = next(m.index for m in c.graph.modes if m.label == "lever=open")
    sim = _run_script(c, [opened], seconds=2.0)
    assert sim.state.mode == c.graph.start  # the lever cannot jump from closed to open
    lever = c.world.index("lever")
    assert abs(sim.state.q[lever] + 0.6) < 1e-6  # and it did not move: the hard row held it


def test_drop_disturbance_returns_to_a_placed_mode(compiled) -> None:
    c = compiled("lever")
    labels = {m.label: m.index for m in c.graph.modes}
    sim = _run_script(c, [labels["lever=arm_hand-lever_grip"]])
    assert sim.state.mode == labels["lever=arm_hand-lever_grip"]
    sim.drop("lever", "closed")
    assert sim.state.mode == labels["lever=closed"]
    assert sim.state.q[c.world.index("lever")] == -0.6
