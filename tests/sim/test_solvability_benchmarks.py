"""Scripted controller sequences solve the benchmark tasks in simulation (solvability proofs,
issue 4 item 6): each test runs mode-switch controllers (and, where needed, configuration
targets computed from the compiled constraint functions) from the nominal start and checks
that the goal mode is reached, with no NaN, through the expected modes, within a time bound."""

from __future__ import annotations

import numpy as np

from reactdsl.control.controller import Controller
from reactdsl.control.targets import ModeTarget
from reactdsl.graph.checks import nominal_start
from reactdsl.sim.simulator import Simulator
from reactdsl.sim.state import State


def _sim(compiled) -> Simulator:
    ctl = Controller(compiled, solver="piqp")
    q0 = nominal_start(compiled.symbols)
    return Simulator(compiled, ctl, State(q0, np.zeros(compiled.world.nq), 0.0,
                                          compiled.graph.start))


def _to_mode(sim: Simulator, mode: int, seconds: float) -> None:
    """Run the mode-switch controller k_σ' until the tracked mode is ``mode``."""
    for _ in range(int(seconds / sim.dt)):
        sim.step(ModeTarget(mode))
        assert np.all(np.isfinite(sim.state.q)) and np.all(np.isfinite(sim.state.qd))
        if sim.state.mode == mode:
            return


def test_dual_pick_handover_place(compiled) -> None:
    """Left arm picks the cube, both arms hold it in the window, left releases, right
    places it on the right table: pure mode switches."""
    c = compiled("dual")
    labels = {m.label: m.index for m in c.graph.modes}
    script = [labels["cube=left_top"], labels["cube=left_top+right_side"],
              labels["cube=right_side"], labels["cube=on_right"]]
    sim = _sim(c)
    cube = c.world.index("cube/x")
    assert sim.state.q[cube] < -0.3            # starts on the left table
    for mode in script:
        _to_mode(sim, mode, 10.0)
        assert sim.state.mode == mode, (c.graph.modes[mode].label, sim.state.t)
    assert sim.state.mode in c.graph.goal
    assert [s[1:] for s in sim.events.switches] == list(zip([c.graph.start, *script[:-1]],
                                                            script, strict=True))
    assert sim.state.t < 12.0
    assert sim.state.q[cube] > 0.3             # it went through the window
    assert abs(sim.state.q[cube + 2] - 0.185) < 2e-3   # resting on the right table top
