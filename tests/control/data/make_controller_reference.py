"""Record the controller's q̈ along fixed runs, the reference of ``test_controller_reference``.

For each task (lever, dual, pr2) and each segment (a start state and a seeded sequence of
targets, a new target every ``SWITCH_EVERY`` steps) the simulator runs the controller and
records per step the tracked mode, the target, q̈ and the row counts of the ``StepResult``.
The states are not stored: the test rebuilds them by integrating the recorded q̈ exactly as
``Simulator.step`` does (q ← q + q̇ Δt + ½Δt² q̈, q̇ ← q̇ + q̈ Δt, t ← t + Δt), which this
script checks bit for bit, and then calls ``Controller.step`` on each state in order (open
loop: a step that differs cannot move the later states).

The committed data were first recorded with the controller of commit e2a31b3, before the
speed-up (the per-(mode, target) plans of the QP), which matched them to ≤ 1e-11; they were
re-recorded with commit
e05bb93, whose results differ on purpose (braking capacities over the constrained motion,
the braking barrier on hard inequality rows, the new fallback tiers), again with 0122665
(boxes rounded in the controller's model), and with the braking spell after a failed main
QP (``fallback.BRAKE_HOLD_S``). Run it only to
re-record after an intended change of the controller's results:

    .venv/bin/python tests/control/data/make_controller_reference.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from reactdsl.compiler import compile_task
from reactdsl.control.controller import Controller
from reactdsl.control.targets import ConfigTarget, ModeTarget, Target
from reactdsl.graph.checks import nominal_start
from reactdsl.sim.safety import all_pairs, random_targets, spread_states
from reactdsl.sim.simulator import Simulator
from reactdsl.sim.state import State

ROOT = Path(__file__).resolve().parents[3]
OUT = Path(__file__).with_name("controller_reference.npz")
TASKS = ("lever", "dual", "pr2")
STEPS = 200
"""Steps per segment (1 s at 200 Hz)."""
SWITCH_EVERY = 25
"""Steps between target changes."""
CONFIG_TARGETS = 4


def target_list(n_modes: int, configs: np.ndarray) -> list[Target]:
    """The targets a run picks from (recorded as indices into this list): every mode, then
    the configurations."""
    return [ModeTarget(k) for k in range(n_modes)] + [ConfigTarget(q) for q in configs]


def starts(compiled) -> list[State]:
    """The nominal start at rest, and a sampled state of another mode, moving."""
    q0 = nominal_start(compiled.symbols)
    out = [State(q0, np.zeros_like(q0), 0.0, compiled.graph.start)]
    spread = spread_states(compiled, all_pairs(compiled), 2 * len(compiled.graph.modes))
    other = next((s for s in spread if s.mode != compiled.graph.start), spread[0])
    rng = np.random.default_rng(7)
    robot = np.array([c.owner != "object" for c in compiled.world.coordinates])
    other.qd = np.where(robot, rng.uniform(-0.5, 0.5, len(robot)), 0.0)
    other.t = 1.25
    out.append(other)
    return out


def record(name: str, folder: Path) -> dict[str, np.ndarray]:
    compiled = compile_task(ROOT / "tasks" / f"{name}.yaml", folder / name)
    rng = np.random.default_rng(0)
    configs = np.array(random_targets(compiled, CONFIG_TARGETS, rng))
    targets = target_list(len(compiled.graph.modes), configs)
    ctl = Controller(compiled)
    out: dict[str, np.ndarray] = {f"{name}_configs": configs}
    for seg, start in enumerate(starts(compiled)):
        ctl.reset()
        sim = Simulator(compiled, ctl, start.copy())
        dt = sim.dt
        q, qd, t = start.q.copy(), start.qd.copy(), start.t
        modes, codes, qdds, counts = [], [], [], []
        for k in range(STEPS):
            if k % SWITCH_EVERY == 0:
                code = int(rng.integers(len(targets)))
                target = targets[code]
            assert np.array_equal(sim.state.q, q) and np.array_equal(sim.state.qd, qd)
            assert sim.state.t == t
            modes.append(sim.state.mode)
            codes.append(code)
            res = sim.step(target)
            qdds.append(res.qdd.copy())
            counts.append((res.hard_rows, res.target_rows, res.collision_rows,
                           ("solved", "braked", "clipped", "relaxed").index(res.status)))
            # the integration the test repeats (Simulator.step, bit for bit)
            q = q + qd * dt + (0.5 * dt**2) * res.qdd
            qd = qd + res.qdd * dt
            t += dt
        p = f"{name}_{seg}_"
        out[p + "q0"], out[p + "qd0"], out[p + "t0"] = start.q, start.qd, np.array(start.t)
        out[p + "mode"] = np.array(modes, dtype=np.int16)
        out[p + "target"] = np.array(codes, dtype=np.int16)
        out[p + "qdd"] = np.array(qdds)
        out[p + "counts"] = np.array(counts, dtype=np.int16)
        statuses = sorted(set(np.array(counts)[:, 3].tolist()))
        print(f"{name} segment {seg}: modes {sorted(set(modes))}, collision rows "
              f"{int(np.sum(np.array(counts)[:, 2]))}, statuses {statuses}, "
              f"targets {codes[::SWITCH_EVERY]}")
    return out


def main() -> None:
    data: dict[str, np.ndarray] = {"tasks": np.array(TASKS), "segments": np.array(2)}
    with tempfile.TemporaryDirectory() as tmp:
        for name in TASKS:
            data.update(record(name, Path(tmp)))
    np.savez_compressed(OUT, **data)
    print(f"wrote {OUT} ({OUT.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
