"""Controller step cost per task, as JSON: µs per step, real-time factor, backends, naive.

For each task: from the nominal start, an episode of random actions (mode switches and
random targets, one per second, seeded) is simulated at the task's rate; every step is timed
(assemble + solve + integrate + mode tracking, collision rows included). Reported per task:

- ``step_us``: µs per step of the default, the native core (``control/native_core.py``):
  one call per decision (1 s, 200 steps), the median over decisions of the call's time per
  step (Python's share per call included);
- ``rt_factor``: (1 / rate_hz) / ``step_us`` — how many times faster than real time on one
  core;
- ``python_step_us``: the median per ``Simulator.step`` of the Python controller (the
  reference, ``REACTDSL_NATIVE=0``), DAQP hot start and PIQP fallback;
- ``piqp_step_us``: the Python controller with PIQP as the only backend;
- ``naive_step_us``: the Python controller evaluating the constraint functions with the
  CasADi virtual machine and numpy arguments instead of the compiled C (the naive
  implementation);
- ``speedup_vs_python``, ``speedup_vs_naive``: their ratios to ``step_us``, same run;
- ``step_cpu_us``, ``python_step_cpu_us``: the same medians in the process's CPU time (on a
  shared machine wall time adds the waits for a core; CPU time is what the run used);
- ``native_vs_python_max_abs``: max |q̈_native − q̈_Python| along the Python run's states
  (the core in ``exact_reference`` mode, stepping through them in order);
- ``daqp_vs_piqp_max_abs``: on the states of the default run, max |q̈_DAQP − q̈_PIQP| with
  PIQP polished to its exact active set (agreement check of the hot-started backend);
- with ``--baseline DIR`` (the ``reactdsl/control`` folder of another checkout, e.g. a git
  worktree of the previous commit: ``git worktree add /tmp/baseline HEAD``):
  ``baseline_step_us`` (the same episode with that controller, in the same run),
  ``speedup_vs_baseline`` and ``baseline_max_abs_qdd`` (max |Δq̈| of the two controllers
  stepping through the default run's states in order). On a shared machine ``--repeat R``
  alternates the default and baseline episodes R times and reports the medians.

    .venv/bin/python benchmarks/controller.py [task ...] [--seconds S]
        [--baseline DIR [--repeat R]]
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from reactdsl.compiler import _functions, compile_task, mode_function_name
from reactdsl.control import targets as target_classes
from reactdsl.control.controller import Controller
from reactdsl.control.qp.piqp_backend import PiqpSolver
from reactdsl.control.targets import ConfigTarget, ModeTarget
from reactdsl.graph.checks import nominal_start
from reactdsl.sim.safety import random_targets
from reactdsl.sim.simulator import Simulator
from reactdsl.sim.state import State

ROOT = Path(__file__).resolve().parents[1]


class NaiveController(Controller):
    """Evaluates the mode functions with the CasADi VM (numpy in, numpy out)."""

    def __init__(self, compiled, **kw):
        super().__init__(compiled, **kw)
        fns = _functions(compiled.symbols, compiled.graph, compiled.constraints)
        self._vm = [fns[mode_function_name(k)] for k in range(len(compiled.graph.modes))]
        self.hard.evaluate = self.evaluate     # every block evaluates through the VM

    def evaluate(self, mode, q, qd, t):
        return tuple(np.asarray(x) for x in self._vm[mode].call([q, qd, t]))


def episode(compiled, controller, seconds: float, seed: int, native: bool = False,
            cpu: list[float] | None = None):
    """(median µs per step, the states and targets met, events) of a random-switching run;
    ``native``: one ``Simulator.advance`` call per decision (timed per decision). ``cpu``
    collects the process's CPU µs per step alongside (the machine may be shared: CPU time
    is what the run itself used, wall time adds the waits for a core)."""
    rng = np.random.default_rng(seed)
    targets = [ModeTarget(k) for k in range(len(compiled.graph.modes))]
    targets += [ConfigTarget(q) for q in random_targets(compiled, 5, rng)]
    q0 = nominal_start(compiled.symbols)
    sim = Simulator(compiled, controller, State(q0, np.zeros_like(q0), 0.0,
                                                compiled.graph.start), native=native)
    if native and sim.native is None:
        raise SystemExit(f"native core unavailable: {controller.native_unavailable}")
    steps = round(1.0 / sim.dt)
    times, states = [], []
    cpu = [] if cpu is None else cpu
    for _ in range(int(seconds)):
        target = targets[rng.integers(len(targets))]
        if native:
            t0, c0 = time.perf_counter_ns(), time.process_time_ns()
            n = sim.advance(target, steps).steps
            times.append((time.perf_counter_ns() - t0) / max(n, 1))
            cpu.append((time.process_time_ns() - c0) / max(n, 1) / 1e3)
            continue
        for _ in range(steps):
            states.append((sim.state.copy(), target))
            t0, c0 = time.perf_counter_ns(), time.process_time_ns()
            sim.step(target)
            times.append(time.perf_counter_ns() - t0)
            cpu.append((time.process_time_ns() - c0) / 1e3)
    return statistics.median(times) / 1e3, states, sim.events


def load_baseline(folder: Path) -> type:
    """The ``Controller`` of another checkout's ``reactdsl/control`` folder, imported as the
    package ``reactdsl._baseline_control`` (its relative imports of the rest of reactdsl
    resolve to this checkout); its ``targets`` module is this checkout's, so that every
    baseline module (the controller, its step plans) takes the same target objects."""
    name = "reactdsl._baseline_control"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            name, folder / "__init__.py", submodule_search_locations=[str(folder)])
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        sys.modules[f"{name}.targets"] = target_classes
        spec.loader.exec_module(module)
    return importlib.import_module(f"{name}.controller").Controller


def bench(name: str, seconds: float, out: Path, baseline: type | None = None,
          repeat: int = 1) -> dict:
    compiled = compile_task(ROOT / "tasks" / f"{name}.yaml", out / name)
    rate = compiled.task.controller.rate_hz
    runs, base_runs, py_runs = [], [], []
    cpu_native: list[float] = []
    cpu_python: list[float] = []
    for _ in range(repeat):
        step_us, _, events = episode(compiled, Controller(compiled), seconds, 0, native=True,
                                     cpu=cpu_native)
        runs.append(step_us)
        py_us, states, _ = episode(compiled, Controller(compiled), seconds, 0, cpu=cpu_python)
        py_runs.append(py_us)
        if baseline is not None:
            base_runs.append(episode(compiled, baseline(compiled), seconds, 0)[0])
    step_us, python_us = statistics.median(runs), statistics.median(py_runs)
    piqp_us, _, _ = episode(compiled, Controller(compiled, solver="piqp"), seconds, 0)
    naive_us, _, _ = episode(compiled, NaiveController(compiled), seconds, 0)
    core = Controller(compiled).native_core()
    core.exact_reference()
    native_diff = 0.0
    py = Controller(compiled)
    for s, target in states:
        a = py.step(s.mode, target, s.q, s.qd, s.t)
        native_diff = max(native_diff, float(np.abs(core.step(s.mode, target, s.q, s.qd,
                                                               s.t)[0] - a.qdd).max()))
    reference = Controller(compiled, solver="piqp")
    reference.solver = PiqpSolver(polish=True)
    check = Controller(compiled)
    worst = 0.0
    for s, target in states[:: max(1, len(states) // 200)]:
        a = check.step(s.mode, target, s.q, s.qd, s.t)
        b = reference.step(s.mode, target, s.q, s.qd, s.t)
        if a.status == b.status == "solved":
            worst = max(worst, float(np.abs(a.qdd - b.qdd).max()))
    result = {
        "task": name, "nq": compiled.world.nq, "rate_hz": rate,
        "steps": len(states), "braked": events.braked, "clipped": events.clipped,
        "step_us": round(step_us, 1), "rt_factor": round(1e6 / rate / step_us, 1),
        "python_step_us": round(python_us, 1), "piqp_step_us": round(piqp_us, 1),
        "naive_step_us": round(naive_us, 1),
        "speedup_vs_python": round(python_us / step_us, 2),
        "speedup_vs_naive": round(naive_us / step_us, 2),
        "native_vs_python_max_abs": native_diff,
        "step_cpu_us": round(statistics.median(cpu_native), 1),
        "python_step_cpu_us": round(statistics.median(cpu_python), 1),
        "step_us_runs": [round(x, 1) for x in runs],
        "python_step_us_runs": [round(x, 1) for x in py_runs],
        "daqp_vs_piqp_max_abs": worst,
    }
    if baseline is not None:
        base_us = statistics.median(base_runs)
        new, old = Controller(compiled), baseline(compiled)
        diff = 0.0
        for s, target in states:
            a = new.step(s.mode, target, s.q, s.qd, s.t)
            b = old.step(s.mode, target, s.q, s.qd, s.t)
            diff = max(diff, float(np.abs(a.qdd - b.qdd).max()))
        result.update({"baseline_step_us": round(base_us, 1),
                       "speedup_vs_baseline": round(base_us / step_us, 2),
                       "baseline_max_abs_qdd": diff,
                       "repeat": repeat,
                       "baseline_step_us_runs": [round(x, 1) for x in base_runs]})
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tasks", nargs="*", default=["lever", "dual", "pr2", "delta"])
    ap.add_argument("--seconds", type=float, default=60.0,
                    help="simulated seconds per run (one random target per second)")
    ap.add_argument("--baseline", type=Path, default=None,
                    help="reactdsl/control folder of another checkout to time against")
    ap.add_argument("--repeat", type=int, default=1,
                    help="alternate the default and baseline episodes this many times")
    args = ap.parse_args()
    out = ROOT / "build" / "bench"
    baseline = load_baseline(args.baseline.resolve()) if args.baseline else None
    results = [bench(n, args.seconds, out, baseline, max(1, args.repeat)) for n in args.tasks]
    print(json.dumps({"benchmark": "controller", "machine": platform.machine(),
                      "load_average_1min": os.getloadavg()[0], "results": results}, indent=1))


if __name__ == "__main__":
    main()
