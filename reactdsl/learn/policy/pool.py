"""Roll-outs in parallel: a decision's plans run in worker processes.

The plans of one decision (``rollout``: the top-k candidates, then the detours) are
independent — each starts from the same state in a private simulator — so W workers cut the
wall time of the roll-out part of a decision by up to W (the batch of k plans takes ⌈k/W⌉
plan times instead of k). Every worker runs the same compiled controllers and integrator from
the same start state, so the outcomes are those of the in-process ``PlanRunner``: on the
lever (tested, detours and run-time obstacles included) and on dual (session 14,
``benchmarks/rollout_workers.py``: the same 20 decisions with W = 1 and 2). Session 13 had
found dual's random-target plans ending up to 1.4 apart: not the pool but a plan's outcome
depending on the plans before it in one process (one collision pair id standing for many
pairs, ``tests/learn/policy/test_plan_order.py``), fixed in controller revision 4. W = 1
(in-process) stays the default: on 2 cores shared with other work more processes rarely
shorten a decision.

Each worker compiles the task (which only loads the cached library the driver built) and
builds its own env once; the env holds ctypes handles and is never pickled. What crosses
the pipe is plain data: the start ``State``, the plan, the run-time obstacles (their
validated task-file descriptions, from which each worker rebuilds the world when they
change) and the ``Outcome``. Workers are spawned (a forked copy of a driver with live
ctypes/OpenMP state is not safe), run single-threaded and die with the driver
(``die_with_parent``).
"""

from __future__ import annotations

import os
import signal
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from ...env.actions import ActionSet
from ...env.task_env import TaskEnv
from ...sim.state import State
from .plans import Outcome, Plan, PlanRunner

_WORKER: dict[str, Any] = {}


def _init(task: str, folder: str, actions: ActionSet, observe_time: bool, gamma: float,
          tolerance: float, parent: int) -> None:
    from ..data.executors import die_with_parent

    die_with_parent(parent)
    # Ctrl-C is the driver's to handle (it closes the pool); a worker would only print
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from ...compiler import compile_task

    compiled = compile_task(task, folder)
    env = TaskEnv(compiled, actions=actions, solver=None, observe_time=observe_time)
    _WORKER.update(env=env, runner=PlanRunner(env, gamma, tolerance), obstacles=())


def _ping(_: int) -> int:
    time.sleep(0.05)  # long enough that the other pings go to other workers
    return os.getpid()


def _run(job: tuple[State, tuple, Plan]) -> Outcome:
    start, obstacles, plan = job
    if obstacles != _WORKER["obstacles"]:
        from ...sim.obstacles import with_obstacle

        env: TaskEnv = _WORKER["env"]
        world = env.compiled.world
        for o in obstacles:
            world = with_obstacle(world, o)
        env.use_world(world)
        _WORKER["obstacles"] = obstacles
    return _WORKER["runner"].run(start, plan)


class PlanPool:
    """``workers`` processes that run plans for ``env``'s task and action set, as
    ``PlanRunner(env, gamma, tolerance)`` would in-process. Close it (or use ``with``)."""

    def __init__(self, env: TaskEnv, gamma: float, tolerance: float, workers: int):
        if workers < 1:
            raise ValueError(f"roll-out workers must be at least 1, not {workers}")
        c = env.compiled
        self.env = env
        self.workers = workers
        self._pool = ProcessPoolExecutor(
            workers, mp_context=get_context("spawn"), initializer=_init,
            initargs=(str(c.path), str(Path(c.folder)), env.actions, env.obs_map.time, gamma,
                      tolerance, os.getpid()))
        # start every worker now (spawned on demand, each compiles on start), so that the
        # first decision is not the one that waits for them
        seen: set[int] = set()
        for _ in range(5):
            seen |= set(self._pool.map(_ping, range(workers)))
            if len(seen) >= workers:
                break

    def run_many(self, start: State, plans: list[Plan]) -> list[Outcome] | None:
        """The outcomes of ``plans`` from ``start``, in order, in ``env``'s current world;
        None when that world is not one the workers can rebuild (``TaskEnv.obstacles_added``
        unknown), so that the caller runs them in-process."""
        obstacles = self.env.obstacles_added
        if obstacles is None:
            return None
        return list(self._pool.map(_run, [(start, obstacles, p) for p in plans]))

    def close(self) -> None:
        self._pool.shutdown(cancel_futures=True)

    def __enter__(self) -> PlanPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
