"""The public Python API: load and compile a task, inspect its mode graph, and run its
controllers by mode name in the simulator. Everything else in the package is internal.

    import reactdsl.api as rd

    task = rd.load("tasks/lever.yaml")             # TaskSpec; raises SpecError
    compiled = rd.compile("tasks/lever.yaml")      # CompiledTask; raises CompileError ...
    rd.modes(compiled)                             # ['lever=closed', 'lever=open', ...]
    rd.mode(compiled, {"lever": "open"})           # 1: a mode by label or state condition
    sim = rd.simulator(compiled)                   # at the nominal start, t = 0
    rd.drive(sim, "lever=arm_hand-lever_grip")     # k_σ' towards that mode until it holds
    sim.state.q, sim.state.mode                    # where it got
    rd.stall(sim, "lever=arm_hand-lever_grip")     # None, or what holds a stopped k_σ'

Units are those of the task file: q in rad or m, q̇ in rad/s or m/s, t in s. Actions of the
learned policy are ``action(compiled, mode)`` for a mode-switch controller (action a < |Σ|
drives towards mode a; the random-target controllers follow, see ``reactdsl.env.actions``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .compiler import CompiledTask, Progress, compile_task
from .control.controller import Controller
from .control.targets import ModeTarget
from .graph.checks import CompileError, nominal_start
from .sim.simulator import Simulator
from .sim.stall import Stall
from .sim.state import State
from .spec import Problem, SpecError, TaskSpec, load_task, load_text
from .spec.rules import Condition

__all__ = [
    "CompileError", "CompiledTask", "Problem", "SpecError", "TaskSpec", "action", "compile",
    "controller", "drive", "joints", "load", "load_text", "mode", "modes", "random_state",
    "simulator", "stall", "start_state", "transitions",
]

load = load_task
"""``load(path) -> TaskSpec``: read and validate a task file (raises ``SpecError``)."""


def compile(path: str | Path, out_dir: str | Path | None = None, *,  # noqa: A001
            flags: list[str] | None = None, progress: Progress | None = None) -> CompiledTask:
    """Compile a task file into ``out_dir`` (default ``./build/<task name>``; cached).

    Raises ``SpecError`` (invalid file), ``CompileError`` (valid but not compilable, located
    at the construct concerned) or ``CodegenError`` (the C compiler failed)."""
    return compile_task(path, out_dir, flags=flags, progress=progress)


def modes(compiled: CompiledTask) -> list[str]:
    """Mode labels in index order, e.g. ``'lever=open'`` or ``'can=left_side+right_side'``."""
    return [m.label for m in compiled.graph.modes]


def transitions(compiled: CompiledTask) -> list[tuple[str, str]]:
    """Transitions as pairs of mode labels (each once; the graph is undirected)."""
    labels = modes(compiled)
    return [(labels[a], labels[b]) for a, b in compiled.graph.transitions]


def joints(compiled: CompiledTask) -> list[str]:
    """Names of the entries of q in order: 'robot/joint', 'robot/base_x', 'object',
    'object/x' ... (free objects: x, y, z, yaw, pitch, roll)."""
    return [c.name for c in compiled.world.coordinates]


def mode(compiled: CompiledTask, which: int | str | Condition) -> int:
    """The index of one mode: an index, a label (``'door=open, lever=closed'``) or a state
    condition (``{'lever': 'open'}``, see docs/dsl.md) that exactly one mode matches.
    Raises ``KeyError`` naming the candidates otherwise."""
    graph = compiled.graph
    if isinstance(which, int):
        if not 0 <= which < len(graph.modes):
            raise KeyError(f"no mode {which}; there are {len(graph.modes)}")
        return which
    if isinstance(which, str):
        found = [m.index for m in graph.modes if m.label == which]
    else:
        found = graph.find(which)
    if len(found) != 1:
        what = "no mode" if not found else f"{len(found)} modes"
        shown = ", ".join(repr(m.label) for m in graph.modes
                          if not found or m.index in found)
        raise KeyError(f"{what} match {which!r}; modes: {shown}")
    return found[0]


def action(compiled: CompiledTask, which: int | str | Condition) -> int:
    """The policy action of the mode-switch controller towards a mode (its index)."""
    return mode(compiled, which)


def controller(compiled: CompiledTask, which: int | str | Condition) -> ModeTarget:
    """The target of the mode-switch controller k_σ' towards a mode, for ``Simulator.step``
    (``sim.step(controller(compiled, 'lever=open'))`` runs one 1/rate_hz step of it)."""
    return ModeTarget(mode(compiled, which))


def start_state(compiled: CompiledTask) -> State:
    """The nominal start: neutral joints, start placements, ``start.q``; q̇ = 0, t = 0, in
    the start mode (loops closed when the task has any)."""
    from .graph.checks import check_loops

    q0 = check_loops(compiled.symbols, compiled.constraints) if compiled.task.loops \
        else nominal_start(compiled.symbols)
    return State(q0, np.zeros_like(q0), 0.0, compiled.graph.start)


def random_state(compiled: CompiledTask, which: int | str | Condition | None = None, *,
                 seed: int = 0) -> State:
    """A valid random state (constraints and collision margin hold) of a mode, default the
    start mode; raises ``NoValidState`` when sampling finds none."""
    from .env.starts import StartSampler

    m = None if which is None else mode(compiled, which)
    return StartSampler(compiled).sample(np.random.default_rng(seed), m)


def simulator(compiled: CompiledTask, state: State | None = None, *,
              solver: str | None = None) -> Simulator:
    """A simulator with the task's QP controller, at ``state`` (default the nominal start)."""
    return Simulator(compiled, Controller(compiled, solver=solver),
                     (state or start_state(compiled)).copy())


def drive(sim: Simulator, which: int | str | Condition, *, timeout_s: float = 10.0) -> bool:
    """Run k_σ' towards a mode until the tracked mode switches to it (True) or ``timeout_s``
    of simulated time passes (False). The target must be a neighbour of the current mode for
    the switch to happen (``transitions``)."""
    target = controller(sim.compiled, which)
    for _ in range(max(1, round(timeout_s / sim.dt))):
        if sim.state.mode == target.mode:
            return True
        sim.step(target)
    return sim.state.mode == target.mode


def stall(sim: Simulator, which: int | str | Condition) -> Stall | None:
    """What holds the mode-switch controller towards a mode when the robot has stopped short
    of it (``drive`` returned False): the collision pairs at their margin, the joint limits
    and hard rows at their bound (``Stall.blockers``, ``Stall.describe()``); None while the
    robot moves or once the target's rows hold."""
    from .sim.stall import episode_stall

    m = mode(sim.compiled, which)
    return episode_stall(sim.compiled, sim.state, ModeTarget(m),
                         f"to {sim.compiled.graph.modes[m].label}")
