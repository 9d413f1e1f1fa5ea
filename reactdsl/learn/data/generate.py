"""The offline data driver: compile once, hand shards to an executor, write them, resume.

``generate(task, out_dir, config, actions)`` makes the data set of paper §V-A (see
``episodes`` for one episode, ``shards`` for the files) with parallel workers, local
processes by default or Ray (``executor="ray"``, a cluster at ``address``). Episode i depends
only on ``(config.seed, i)``, so the files are byte for byte the same whatever the executor,
the number of workers or the interruptions. Calling it again on the same folder continues an
interrupted run (finished shards are kept); a folder made with another task, env timing,
config or action set is refused with ``ValueError``.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from ... import __version__
from ...compiler import CompiledTask, compile_task
from ...control.revision import CONTROLLER_REVISION
from ...env import ActionSet
from ...env.observation import observes_time
from ..common.progress import progress_bar
from .config import GenerationConfig
from .executors import EpisodeDone, Event, ShardDone, WorkerSpec, run_local, run_ray
from .shards import (
    FORMAT,
    FORMAT_VERSION,
    METADATA,
    check_identity,
    finished_shards,
    locked,
    prepare_dir,
    read_metadata,
    remove_stale_temporaries,
    shard_name,
    write_metadata,
    write_shard,
)

Executor = Literal["local", "ray"]


@dataclass(frozen=True)
class DatasetInfo:
    """What a ``generate`` call left on disk and what it did itself.

    Totals (the whole data set): ``episodes``, ``transitions``, ``terminal`` (transitions with
    done = 1), ``shards``. This call: ``generated_shards``, ``skipped_shards`` (already on
    disk), ``generated_transitions``, ``wall_s`` (s, worker start-up included), ``executor``,
    ``workers`` (processes or actors started; None: Ray's choice on a cluster).
    """

    out_dir: Path
    episodes: int
    transitions: int
    terminal: int
    shards: int
    generated_shards: int
    skipped_shards: int
    generated_transitions: int
    wall_s: float
    executor: Executor
    workers: int | None

    @property
    def transitions_per_s(self) -> float:
        """Transitions made by this call per second of its wall time."""
        return self.generated_transitions / self.wall_s if self.wall_s > 0 else 0.0


def identity(compiled: CompiledTask, config: GenerationConfig, actions: ActionSet,
             observe_time: bool | None = None) -> dict[str, Any]:
    """What makes a data set: two runs with equal identities make the same files.

    ``controller`` is the controllers' revision (``control/revision.py``): the same seeds
    make other transitions when a controller's results change.

    The task hash leaves out the ``learning`` section; of it, the decision rate and the time
    limit shape the episodes, so they are part of ``env`` here, and so does the observation's
    layout where it lacks the time entry (``"time": false``; data sets made before t could be
    left out have no such key, and all observe t, so their identity is unchanged).
    """
    # here, not at the top: ``..common`` pulls in torch, which the workers import this
    # package without
    from ..common.task_hash import task_hash

    learning = compiled.task.learning
    env: dict[str, Any] = {"starts": "any", "decision_hz": learning.decision_hz,
                           "horizon_s": learning.horizon_s}
    if not (observes_time(compiled) if observe_time is None else observe_time):
        env["time"] = False
    return {
        "format_version": FORMAT_VERSION,
        "controller": CONTROLLER_REVISION,
        "task": {"name": compiled.task.name, "hash": task_hash(compiled)},
        "env": env,
        "config": config.to_json(),
        "actions": actions.to_json(),
    }


def _check_actions(compiled: CompiledTask, actions: ActionSet) -> None:
    labels = tuple(m.label for m in compiled.graph.modes)
    if tuple(actions.modes) != labels:
        raise ValueError(f"the action set's modes {list(actions.modes)} are not the task's "
                         f"modes {list(labels)}")
    if actions.configs.ndim != 2 or actions.configs.shape[1] != compiled.world.nq:
        raise ValueError(f"the action set's targets have shape {actions.configs.shape}; the "
                         f"task has {compiled.world.nq} coordinates")


def _new_metadata(ident: dict[str, Any], compiled: CompiledTask, config: GenerationConfig,
                  actions: ActionSet, observe_time: bool) -> dict[str, Any]:
    n_modes = len(compiled.graph.modes)
    return {
        "format": FORMAT,
        **ident,
        "task_path": str(Path(compiled.path).resolve()),
        "observation_dim": 2 * compiled.world.nq + int(observe_time) + n_modes,
        "n_actions": len(actions),
        "reactdsl_version": __version__,
        "n_shards": config.n_shards,
        "complete": False,
        "counts": {"episodes": 0, "transitions": 0, "terminal": 0},
        "shards": [],
        "wall_s": 0.0,
        "runs": [],
    }


def _set_shards(meta: dict[str, Any], entries: dict[int, dict[str, Any]]) -> None:
    ordered = [entries[k] for k in sorted(entries)]
    meta["shards"] = ordered
    meta["counts"] = {"episodes": sum(e["episodes"][1] - e["episodes"][0] for e in ordered),
                      "transitions": sum(e["transitions"] for e in ordered),
                      "terminal": sum(e["terminal"] for e in ordered)}
    meta["complete"] = len(ordered) == meta["n_shards"]


class _Bar:
    """Rich progress on stderr: episodes done / total, transitions per second of this run."""

    def __init__(self, total: int, done: int, enabled: bool):
        self.t0 = time.perf_counter()
        self.transitions = 0
        self.progress, self.task = progress_bar("data", total, completed=done, unit="episodes",
                                                note="– transitions/s", enabled=enabled)

    def advance(self, episodes: int, transitions: int) -> None:
        self.transitions += transitions
        rate = self.transitions / max(time.perf_counter() - self.t0, 1e-9)
        self.progress.update(self.task, advance=episodes, note=f"{rate:,.1f} transitions/s")

    def __enter__(self) -> _Bar:
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()


class _Record:
    """One call's bookkeeping: writes each finished shard, then the metadata that lists it."""

    def __init__(self, out: Path, config: GenerationConfig, meta: dict[str, Any],
                 entries: dict[int, dict[str, Any]], executor: Executor,
                 workers: int | None):
        self.out, self.config, self.meta, self.entries = out, config, meta, entries
        self.run: dict[str, Any] = {"executor": executor, "workers": workers, "shards": 0,
                                    "transitions": 0, "wall_s": 0.0, "finished": False,
                                    "reactdsl_version": __version__}
        meta["runs"].append(self.run)
        self.t0 = time.perf_counter()
        self.shown: dict[int, tuple[int, int]] = {}  # shard -> (episodes, transitions) shown

    def take(self, event: Event, bar: _Bar) -> None:
        if isinstance(event, EpisodeDone):
            if event.shard in self.entries:  # late news of a shard already written
                return
            eps, trans = self.shown.get(event.shard, (0, 0))
            self.shown[event.shard] = (eps + 1, trans + event.transitions)
            bar.advance(1, event.transitions)
            return
        assert isinstance(event, ShardDone)
        k, data = event.shard, event.data
        episodes = self.config.shard_episodes(k)
        self.entries[k] = write_shard(self.out / shard_name(k), data, episodes)
        eps, trans = self.shown.pop(k, (0, 0))
        bar.advance(len(episodes) - eps, len(data) - trans)
        self.run["shards"] += 1
        self.run["transitions"] += len(data)
        self._save()

    def _save(self) -> None:
        self.run["wall_s"] = time.perf_counter() - self.t0
        self.meta["wall_s"] = sum(r["wall_s"] for r in self.meta["runs"])
        _set_shards(self.meta, self.entries)
        write_metadata(self.out, self.meta)

    def close(self) -> None:
        """Write the final metadata (also after an error or Ctrl-C: what was made is kept)."""
        self._save()


def generate(task: str | Path, out_dir: str | Path, config: GenerationConfig,
             actions: ActionSet, *, workers: int | None = None,
             executor: Executor = "local", address: str | None = None,
             build_dir: str | Path | None = None, progress: bool = True,
             observe_time: bool | None = None) -> DatasetInfo:
    """Make (or complete) the offline data set of ``task`` in ``out_dir``.

    :param workers: worker processes (local) or actors (Ray); None: ``os.cpu_count()``
        (local, and a local Ray instance) or the cluster's CPUs (Ray at ``address``).
    :param executor: "local" (processes on this machine) or "ray".
    :param address: a Ray cluster (``ray.init(address=…)``); None starts a local instance.
    :param build_dir: where the task is compiled (default ``build/<task>``, cached).
    :param progress: show a progress bar on stderr.
    :param observe_time: whether the observations have the time entry (None: the task's
        ``learning.observe_time``, ``env.observation.observes_time``).
    :raises ValueError: a bad argument, an output folder that is not a data set, or one made
        with another task hash, env timing, config or action set.
    """
    if executor not in ("local", "ray"):
        raise ValueError(f"executor must be 'local' or 'ray', not {executor!r}")
    if address is not None and executor != "ray":
        raise ValueError("address is the Ray cluster's: use it with executor='ray'")
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise ValueError(f"workers must be ≥ 1, got {workers!r}")
    task_path = Path(task).resolve()
    compiled = compile_task(task_path, build_dir)
    _check_actions(compiled, actions)
    if observe_time is None:
        observe_time = observes_time(compiled)
    ident = identity(compiled, config, actions, observe_time)
    out = Path(out_dir)
    prepare_dir(out)
    with locked(out):
        # read again under the lock: another run may have started the folder meanwhile
        existing = read_metadata(out) if (out / METADATA).exists() else None
        if existing is not None:
            check_identity(existing, ident, out)
        remove_stale_temporaries(out)
        meta = existing if existing is not None else _new_metadata(ident, compiled, config,
                                                                   actions, observe_time)
        entries = finished_shards(out, config, meta["shards"])
        _set_shards(meta, entries)
        write_metadata(out, meta)  # a new data set: before any shard, so shards are ours
        todo = [k for k in range(config.n_shards) if k not in entries]
        skipped = len(entries)
        spec = WorkerSpec(task=str(task_path), build_dir=str(compiled.folder.resolve()),
                          actions=actions.to_json(), config=config.to_json(),
                          observe_time=observe_time)
        # never more workers than shards to make
        n_workers: int | None
        if not todo:
            n_workers = 0
        elif executor == "ray" and workers is None and address is not None:
            n_workers = None  # the cluster's CPUs, known once connected
        else:
            n_workers = min(workers or os.cpu_count() or 1, len(todo))
        events: Iterator[Event] = (run_local(spec, todo, n_workers or 1) if executor == "local"
                                   else run_ray(spec, todo, n_workers, address))
        record = _Record(out, config, meta, entries, executor, n_workers)
        try:
            if todo:
                with contextlib.closing(events), _Bar(config.episodes,
                                                      meta["counts"]["episodes"],
                                                      progress) as bar:
                    for event in events:
                        record.take(event, bar)
            record.run["finished"] = True
        finally:
            record.close()
    run = record.run
    counts = meta["counts"]
    return DatasetInfo(out_dir=out, episodes=counts["episodes"],
                       transitions=counts["transitions"], terminal=counts["terminal"],
                       shards=config.n_shards, generated_shards=run["shards"],
                       skipped_shards=skipped, generated_transitions=run["transitions"],
                       wall_s=run["wall_s"], executor=executor, workers=n_workers)
