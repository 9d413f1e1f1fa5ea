"""Solve the lever task with a scripted sequence of mode-switch controllers, in simulation.

    python examples/solve_lever.py [tasks/lever.yaml]

Compiles the task, starts in its start mode and runs k_σ' towards "grasp", then towards
"open": the controllers derived from the constraints do the rest (collision avoidance
included). Prints the mode switches, the time and the controller's cost per step.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from reactdsl.compiler import compile_task
from reactdsl.control.controller import Controller
from reactdsl.control.targets import ModeTarget
from reactdsl.graph.checks import nominal_start
from reactdsl.sim.simulator import Simulator
from reactdsl.sim.state import State


def main(path: str) -> int:
    compiled = compile_task(path)
    graph = compiled.graph
    held = next(m.index for m in graph.modes if m.held())
    goal = graph.goal[0]
    q0 = nominal_start(compiled.symbols)
    sim = Simulator(compiled, Controller(compiled), State(q0, np.zeros_like(q0), 0.0,
                                                          graph.start))
    t0 = time.perf_counter()
    for target in (held, goal):
        for _ in range(round(10.0 / sim.dt)):
            sim.step(ModeTarget(target))
            if sim.state.mode == target:
                break
    wall = time.perf_counter() - t0
    for t, a, b in sim.events.switches:
        print(f"t = {t:5.2f} s: {graph.modes[a].label}  ->  {graph.modes[b].label}")
    ok = sim.state.mode in graph.goal
    print(f"{'goal reached' if ok else 'goal NOT reached'} after {sim.state.t:.2f} s simulated; "
          f"{1e6 * wall / sim.events.steps:.0f} µs per 200 Hz step "
          f"({sim.dt * sim.events.steps / wall:.1f}x real time), "
          f"{sim.events.braked} braked steps")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "tasks/lever.yaml"))
