"""Where shards are made: local worker processes or Ray actors.

Both executors run the same :class:`ShardWorker` — one env per worker, built once (the env
holds ctypes handles to the compiled library and pinocchio objects, so it is never pickled:
each worker compiles the task, which only loads the cached library the driver built, and
keeps its env for all its shards). Both stream events to the driver, which alone writes
files:

- :class:`EpisodeDone` (local executor only): an episode of a shard finished, for progress;
- :class:`ShardDone`: a shard's transitions.

Shards arrive in completion order; their content does not depend on it (``episodes``).

Local: ``concurrent.futures.ProcessPoolExecutor`` with the "spawn" context (a forked copy of
a driver with live ctypes/OpenMP state is not safe). Workers ignore SIGINT, so Ctrl-C
reaches the driver only, which then terminates them; a worker killed from outside breaks the
pool, reported as ``RuntimeError`` (the finished shards are kept). Workers die with the
driver whatever ends it, SIGKILL included: on Linux the kernel sends them SIGKILL when it
exits (``prctl(PR_SET_PDEATHSIG)``), and everywhere a watchdog thread exits a worker whose
parent process is gone (within ``WATCHDOG_S``); multiprocessing's resource tracker then sees
its pipe close and exits too.

Ray: actors with one CPU each, ``max_restarts``/``max_task_retries`` so that a lost node's
shard is redone elsewhere (a shard is deterministic, so a retry gives the same data). Results
come back as arrays, so the workers need no shared file system — but the task file, its
models and reactdsl must be at the same paths on every node (each node compiles, or finds
cached, its own library).

Workers run single-threaded (``OMP_NUM_THREADS=1`` etc.): one worker per core, and BLAS or
OpenMP threads inside each would only compete for the same cores.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from queue import Empty
from typing import Any, NamedTuple

from ...compiler import compile_task
from ...env import ActionSet, TaskEnv
from .config import GenerationConfig
from .episodes import EpisodeArrays, data_episode

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
"""Environment variables set to 1 in the workers."""

WATCHDOG_S = 1.0
"""How often a local worker checks that its driver is still alive (s)."""

RAY_MAX_RESTARTS = 2
"""Restarts of a dead Ray actor (and retries of its shard) before the run fails."""


@dataclass(frozen=True)
class WorkerSpec:
    """What a worker needs to build its env: plain data (picklable, JSON-like)."""

    task: str
    """Absolute path of the task file."""
    build_dir: str
    """Absolute path of the compiled task's folder (the driver compiled into it first)."""
    actions: dict[str, Any]
    """``ActionSet.to_json()``."""
    config: dict[str, Any]
    """``GenerationConfig.to_json()``."""
    observe_time: bool = True
    """Whether the observations have the time entry (``env.observation``)."""


class EpisodeDone(NamedTuple):
    shard: int
    episode: int
    transitions: int


class ShardDone(NamedTuple):
    shard: int
    data: EpisodeArrays


Event = EpisodeDone | ShardDone


class ShardWorker:
    """One env, reused: ``run(shard)`` makes the shard's episodes in order."""

    def __init__(self, spec: WorkerSpec):
        compiled = compile_task(spec.task, spec.build_dir)
        self.config = GenerationConfig.from_json(spec.config)
        self.env = TaskEnv(compiled, actions=ActionSet.from_json(spec.actions), starts="any",
                           observe_time=spec.observe_time)

    def run(self, shard: int,
            on_episode: Callable[[EpisodeDone], None] | None = None) -> EpisodeArrays:
        parts = []
        for i in self.config.shard_episodes(shard):
            part = data_episode(self.env, i, self.config)
            parts.append(part)
            if on_episode is not None:
                on_episode(EpisodeDone(shard, i, len(part)))
        return EpisodeArrays.concatenate(parts)


def _single_threaded() -> None:
    for var in THREAD_VARS:
        os.environ[var] = "1"
    if "torch" in sys.modules:  # not imported by the workers' code; just in case
        sys.modules["torch"].set_num_threads(1)


# ---- local processes -----------------------------------------------------------------------
_WORKER: ShardWorker | None = None
_QUEUE: Any = None


def die_with_parent(parent: int) -> None:
    """End this process when ``parent`` ends, however it ends (SIGKILL included)."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):
            pass  # the watchdog below still applies

    def watch() -> None:
        while True:
            if os.getppid() != parent:  # re-parented: the driver is gone
                os._exit(1)
            time.sleep(WATCHDOG_S)

    if os.getppid() != parent:  # the driver died before we got here
        os._exit(1)
    threading.Thread(target=watch, name="reactdsl-parent-watchdog", daemon=True).start()


def _init_local_worker(spec: WorkerSpec, queue: Any, parent: int | None = None) -> None:
    """Pool initializer: runs once in each worker process."""
    global _WORKER, _QUEUE
    if parent is not None:
        die_with_parent(parent)
    # Ctrl-C is the driver's to handle: it terminates the workers
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _single_threaded()
    _QUEUE = queue
    _WORKER = ShardWorker(spec)


def _run_local_shard(shard: int) -> EpisodeArrays:
    assert _WORKER is not None, "the pool initializer did not run"
    return _WORKER.run(shard, on_episode=_QUEUE.put)


@contextlib.contextmanager
def _thread_vars_for_children() -> Iterator[None]:
    """Set ``THREAD_VARS`` to 1 while worker processes are spawned (they inherit
    ``os.environ`` at start, before any library reads them), then restore them."""
    saved = {var: os.environ.get(var) for var in THREAD_VARS}
    os.environ.update({var: "1" for var in THREAD_VARS})
    try:
        yield
    finally:
        for var, value in saved.items():
            if value is None:
                os.environ.pop(var, None)
            else:
                os.environ[var] = value


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Stop the pool's workers now (running shards are lost; they are redone on resume)."""
    terminate = getattr(pool, "terminate_workers", None)  # Python ≥ 3.14
    if terminate is not None:
        terminate()
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for p in processes:
        p.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        p.join(timeout=5)


def run_local(spec: WorkerSpec, shards: Sequence[int], workers: int) -> Iterator[Event]:
    """Make ``shards`` in ``workers`` local processes; yield events as they happen."""
    if not shards:
        return
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    n = max(1, min(workers, len(shards)))
    with _thread_vars_for_children():
        pool = ProcessPoolExecutor(max_workers=n, mp_context=ctx,
                                   initializer=_init_local_worker,
                                   initargs=(spec, queue, os.getpid()))
        # submitted in shard order, so that shards finish roughly in order (an interruption
        # leaves a prefix plus a few); the workers are spawned during these submits
        futures: dict[Future[EpisodeArrays], int] = {
            pool.submit(_run_local_shard, k): k for k in shards}
    pending = set(futures)
    clean = False

    def drain() -> Iterator[EpisodeDone]:
        while True:
            try:
                yield queue.get_nowait()
            except Empty:
                return

    try:
        while pending:
            done, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
            yield from drain()
            for f in sorted(done, key=futures.__getitem__):
                try:
                    data = f.result()
                except BrokenProcessPool as e:
                    raise RuntimeError(
                        "a data worker process failed to start or died (killed, out of "
                        "memory; see any error above); the shards written so far are kept: "
                        "run again to resume") from e
                yield ShardDone(futures[f], data)
        clean = True
    finally:
        if clean:
            pool.shutdown(wait=True)
        else:
            _terminate(pool)
        # the queue's feeder thread must not block interpreter exit on unread items
        queue.cancel_join_thread()
        queue.close()


# ---- Ray -----------------------------------------------------------------------------------
class _RayShardWorker:
    """The Ray actor (wrapped by ``ray.remote`` in ``run_ray``, so ray stays optional)."""

    def __init__(self, spec: WorkerSpec):
        _single_threaded()
        self.worker = ShardWorker(spec)

    def run(self, shard: int) -> EpisodeArrays:
        return self.worker.run(shard)


def ray_available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def run_ray(spec: WorkerSpec, shards: Sequence[int], workers: int | None,
            address: str | None) -> Iterator[Event]:
    """Make ``shards`` on Ray actors; yield a ``ShardDone`` per shard as it finishes.

    ``address``: an existing cluster (``ray.init(address=…)``); None: a local Ray instance
    with ``workers`` CPUs, shut down afterwards. An already initialised Ray is used as it is.
    ``workers`` None: one actor per CPU of the cluster. At most one actor per shard.
    """
    if not shards:
        return
    try:
        import ray
    except ImportError as e:
        raise ValueError("executor 'ray' needs the ray package: pip install 'reactdsl[ray]'") from e
    started = False
    if not ray.is_initialized():
        if address is not None:
            ray.init(address=address, logging_level="warning")
        else:
            ray.init(num_cpus=workers or os.cpu_count() or 1, include_dashboard=False,
                     logging_level="warning")
        started = True
    actors: list[Any] = []
    try:
        if workers is None:
            workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        actor_class = ray.remote(num_cpus=1, max_restarts=RAY_MAX_RESTARTS,
                                 max_task_retries=RAY_MAX_RESTARTS)(_RayShardWorker)
        env_vars = {var: "1" for var in THREAD_VARS}
        actors = [actor_class.options(runtime_env={"env_vars": env_vars}).remote(spec)
                  for _ in range(max(1, min(workers, len(shards))))]
        todo = deque(shards)
        inflight: dict[Any, tuple[Any, int]] = {}

        def submit(actor: Any) -> None:
            if todo:
                k = todo.popleft()
                inflight[actor.run.remote(k)] = (actor, k)

        for actor in actors:
            submit(actor)
        while inflight:
            ready, _ = ray.wait(list(inflight), num_returns=1)
            actor, k = inflight.pop(ready[0])
            try:
                data = ray.get(ready[0])
            except ray.exceptions.RayActorError as e:
                first_line = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
                raise RuntimeError(
                    f"a Ray data worker failed or died ({first_line}); the shards written so "
                    "far are kept: run again to resume") from e
            submit(actor)
            yield ShardDone(k, data)
    finally:
        for actor in actors:
            with contextlib.suppress(Exception):
                ray.kill(actor)
        if started:
            ray.shutdown()
