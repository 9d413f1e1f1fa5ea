"""The paper's protocol for the constraint planner (§V-B): plan once, execute disturbed.

Trial i plans from a valid random state of the start mode drawn from ``rng([seed, i, 1])``
(search randomness ``rng([seed, i, 2])``), then executes the plan closed-loop
(``plan.execute``) from a second valid random state of the same mode, ``rng([seed, i])``:
the very start that ``learn.evaluate`` gives a policy in trial i, so planner and policies
face the same 100 starts. Success: the goal set is reached within the horizon (60 s by
default); no plan within the budget is a failure. Reported: success rate, planning success,
execution time of the successful executions, planning time (wall and CPU) and
planning + execution. Trials run in spawned worker processes.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from ..control.revision import CONTROLLER_REVISION
from .planner import PlannerConfig


@dataclass
class PlannerTrial:
    planned: bool
    success: bool
    planning_s: float
    cpu_s: float
    exec_time_s: float
    """Simulated execution time (s): until the goal, or until the plan ran out or 60 s."""
    nodes: int
    steps: int
    modes: list[str]
    closest: str = ""
    """The planning tree's mode closest to the goal (where a failed search got to)."""


@dataclass
class PlannerEvaluation:
    trials: list[PlannerTrial]
    seed: int
    budget_s: float
    wall_s: float
    workers: int
    task: str = ""

    def summary(self) -> dict[str, Any]:
        ok = [r for r in self.trials if r.success]
        planned = [r for r in self.trials if r.planned]
        mean = (lambda xs: float(np.mean(xs)) if xs else None)  # noqa: E731
        return {
            "task": self.task, "method": "constraint planner", "trials": len(self.trials),
            "seed": self.seed, "budget_s": self.budget_s,
            "success_rate": len(ok) / max(1, len(self.trials)),
            "planning_success_rate": len(planned) / max(1, len(self.trials)),
            "execution_time_s": mean([r.exec_time_s for r in ok]),
            "planning_time_s": mean([r.planning_s for r in planned]),
            "planning_cpu_s": mean([r.cpu_s for r in planned]),
            "planning_plus_execution_s": mean([r.planning_s + r.exec_time_s for r in ok]),
            "nodes_mean": mean([r.nodes for r in self.trials]),
            "wall_s": self.wall_s, "workers": self.workers,
            "controller_revision": CONTROLLER_REVISION,
        }

    def to_json(self) -> dict[str, Any]:
        return {"summary": self.summary(), "trials": [asdict(r) for r in self.trials]}


_WORKER: dict[str, Any] = {}


def _init(task: str, build_dir: str | None, config: PlannerConfig) -> None:
    from ..compiler import compile_task
    from ..env.starts import StartSampler
    from .planner import ConstraintPlanner

    compiled = compile_task(task, build_dir)
    _WORKER.update(compiled=compiled, starts=StartSampler(compiled),
                   planner=ConstraintPlanner(compiled, config=config))


def _trial(args: tuple[int, int]) -> PlannerTrial:
    from ..sim.simulator import Simulator
    from .plan import execute

    seed, i = args
    compiled, starts, planner = _WORKER["compiled"], _WORKER["starts"], _WORKER["planner"]
    plan_start = starts.sample(np.random.default_rng([seed, i, 1]))
    res = planner.plan(plan_start, np.random.default_rng([seed, i, 2]))
    if res.plan is None:
        return PlannerTrial(False, False, res.planning_s, res.cpu_s, 0.0, res.nodes, 0, [],
                            res.closest)
    exec_start = starts.sample(np.random.default_rng([seed, i]))
    planner.controller.reset()
    sim = Simulator(compiled, planner.controller, exec_start)
    ex = execute(res.plan, sim, planner.goal, compiled.task.learning.horizon_s)
    return PlannerTrial(True, ex.success, res.planning_s, res.cpu_s, ex.time_s, res.nodes,
                        len(res.plan.steps), ex.modes, res.closest)


def evaluate_planner(task: str | Path, *, trials: int = 100, seed: int = 0,
                     config: PlannerConfig | None = None, workers: int | None = None,
                     build_dir: str | Path | None = None, progress: bool = True,
                     on_trial=None, done: list[PlannerTrial] | None = None
                     ) -> PlannerEvaluation:
    """Run ``trials`` plan-then-execute trials; ``on_trial(i, trial)`` after each.
    ``done``: trials 0..len(done)−1 already run (resuming), kept and not rerun."""
    from ..compiler import compile_task
    from ..learn.common.progress import progress_bar

    compile_task(task, build_dir)  # fail here, clearly, before any worker starts
    config = config or PlannerConfig()
    n_workers = max(1, min(workers or os.cpu_count() or 1, trials - len(done or [])))
    args = (str(task), None if build_dir is None else str(build_dir), config)
    results: list[PlannerTrial] = list(done or [])[:trials]
    jobs = [(seed, i) for i in range(len(results), trials)]
    t0 = time.perf_counter()
    bar, tid = progress_bar("planner trials", trials, completed=len(results), unit="trials",
                            enabled=progress)

    def advance(r: PlannerTrial) -> None:
        results.append(r)
        if on_trial is not None:
            on_trial(len(results) - 1, r)
        ok = sum(x.success for x in results)
        bar.update(tid, advance=1, note=f"success {ok}/{len(results)}")

    with bar:
        if not jobs:
            pass
        elif n_workers == 1:
            _init(*args)
            for j in jobs:
                advance(_trial(j))
        else:
            with ProcessPoolExecutor(n_workers, mp_context=get_context("spawn"),
                                     initializer=_init, initargs=args) as pool:
                for r in pool.map(_trial, jobs):
                    advance(r)
    return PlannerEvaluation(results, seed, config.budget_s, time.perf_counter() - t0,
                             n_workers, str(task))
