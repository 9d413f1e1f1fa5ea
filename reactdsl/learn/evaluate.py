"""Evaluation protocol (paper Tables I, II): a policy from many valid random starts.

Trial i starts from a valid random state of the task's start mode drawn from
``default_rng([seed, i])`` (the same starts for every policy and worker count), runs one
episode (``episode.run_episode``) with or without rollout, and succeeds when the goal set is
reached within the horizon (60 s by default). Reported: success rate, execution time of the
successful trials (mean, median, min, max), decisions, back-and-forth switches (the paper's
failure mode), braked/clipped controller steps, wall time. Trials run in worker processes
(spawned; each builds its env and loads the policy once).
"""

from __future__ import annotations

import os
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.revision import CONTROLLER_REVISION
from .common.progress import progress_bar
from .episode import EpisodeResult

if TYPE_CHECKING:
    from .policy.rollout import RolloutConfig


@dataclass
class Evaluation:
    trials: list[EpisodeResult]
    rollout: bool
    seed: int
    wall_s: float
    workers: int
    policy: str = ""
    task: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def success_rate(self) -> float:
        return float(np.mean([r.success for r in self.trials])) if self.trials else 0.0

    def summary(self) -> dict[str, Any]:
        ok = [r.time_s for r in self.trials if r.success]
        stat = (lambda f: float(f(ok)) if ok else None)  # noqa: E731
        return {
            "task": self.task, "policy": self.policy, "trials": len(self.trials),
            "rollout": self.rollout, "seed": self.seed,
            "success_rate": self.success_rate,
            "time_s": {"mean": stat(np.mean), "median": stat(np.median), "min": stat(np.min),
                       "max": stat(np.max)},
            "decisions_mean": float(np.mean([r.decisions for r in self.trials])),
            "back_and_forth_per_episode": float(np.mean([r.back_and_forth
                                                         for r in self.trials])),
            "episodes_with_back_and_forth": int(sum(r.back_and_forth > 0 for r in self.trials)),
            "braked_steps": int(sum(r.braked for r in self.trials)),
            "clipped_steps": int(sum(r.clipped for r in self.trials)),
            "min_distance_m": float(min((r.min_distance for r in self.trials), default=np.inf)),
            **self._stalls(), **self._decide_times(),
            "wall_s": self.wall_s, "workers": self.workers,
            # which controllers made these figures (control/revision.py)
            "controller_revision": CONTROLLER_REVISION, **self.extra,
        }

    def _decide_times(self) -> dict[str, Any]:
        """Wall time per decision over every trial (s; this machine, its load included), and
        the decisions that took longer than the decision period (late for real time)."""
        times = [d for r in self.trials for d in r.decide_s]
        if not times:
            return {}
        return {"decide_s": {"mean": float(np.mean(times)), "median": float(np.median(times)),
                             "p99": float(np.percentile(times, 99)), "max": float(np.max(times)),
                             "late": int(sum(d > r.period_s for r in self.trials
                                             for d in r.decide_s)),
                             "period_s": self.trials[0].period_s}}

    def _stalls(self) -> dict[str, Any]:
        """Failed trials that ended with the controller at rest, and the bodies, limits and
        rows that held them, most frequent first (each counted once per trial)."""
        stalls = [r.extra["stall"] for r in self.trials if r.extra and "stall" in r.extra]
        # each blocker once per trial, in the diagnosis's order (a set's order would follow
        # the process's string hashing, so ties between blockers came out in any order)
        held = Counter(k for s in stalls
                       for k in dict.fromkeys(f"{b['kind']} {b['name']}" for b in s["blockers"]))
        return {"stalled_trials": len(stalls),
                "stalled_by": [{"blocker": k, "trials": n} for k, n in held.most_common(5)]}

    def to_json(self) -> dict[str, Any]:
        return {"summary": self.summary(), "trials": [r.to_json() for r in self.trials]}


_WORKER: dict[str, Any] = {}


def _init(task: str, policy: str, build_dir: str | None, rollout: RolloutConfig,
          rollout_workers: int = 1, parent: int | None = None) -> None:
    if parent is not None:  # a worker process: it ends with the driver, SIGKILL included
        from .data.executors import die_with_parent

        die_with_parent(parent)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import torch

    from ..compiler import compile_task
    from ..env.task_env import TaskEnv
    from .policy import Decider, Policy

    torch.set_num_threads(1)
    compiled = compile_task(task, build_dir)
    pol = Policy.load(policy, compiled)
    env = TaskEnv(compiled, actions=pol.actions, observe_time=pol.observes_time)
    _WORKER.update(env=env, decider=Decider(pol, env, rollout, workers=rollout_workers))


@dataclass(frozen=True)
class TrialOptions:
    """Disturbance of a trial (``disturb``), its undisturbed duration, and where to write
    a replay page when it fails."""

    disturb: Any = None
    reference_s: float = 60.0
    html_failures: str | None = None


def _trial(args: tuple) -> EpisodeResult:
    from .episode import run_episode

    seed, i, *rest = args
    env = _WORKER["env"]
    start = env.sampler.sample(np.random.default_rng([seed, i]))
    if not rest:
        res = run_episode(env, _WORKER["decider"], start=start)
    else:
        from .disturb.trial import disturbed_trial

        res = disturbed_trial(env, _WORKER["decider"], start, seed, i, rest[0])
    return _with_stall(env, res)


def _with_stall(env, res: EpisodeResult) -> EpisodeResult:
    """A failed trial that ended at rest short of its last controller's target gets what held
    it (``sim.stall``) under ``extra["stall"]``."""
    if res.success or not res.actions:
        return res
    from ..sim.stall import episode_stall

    a = res.actions[-1]
    stall = episode_stall(env.compiled, env.state, env.actions.target(a), env.actions.label(a))
    if stall is not None:
        res.extra = {**(res.extra or {}), "stall": stall.to_json()}
    return res


def evaluate(task: str | Path, policy: str | Path, *, trials: int = 100, seed: int = 0,
             rollout: RolloutConfig | None = None, workers: int | None = None,
             build_dir: str | Path | None = None, progress: bool = True,
             options: list[TrialOptions] | None = None, rollout_workers: int = 1,
             journal: str | Path | None = None, say=print) -> Evaluation:
    """Run ``trials`` episodes; ``rollout`` None: the task's ``learning.rollout``;
    ``options[i]``: trial i's disturbance and measurements (``disturb.trial``);
    ``rollout_workers``: processes each trial worker runs its roll-outs in (``pool``: the
    same decisions); ``journal``: a file that keeps each finished trial (``learn.journal``),
    so that a run stopped half-way resumes with the trials it had (the caller removes it once
    the report is written). ``wall_s`` is this run's wall time; ``resumed_trials`` in the
    summary counts the trials kept."""
    from ..compiler import compile_task
    from .policy import Policy, RolloutConfig

    compiled = compile_task(task, build_dir)
    Policy.load(policy, compiled)  # fail here, clearly, before any worker starts
    if rollout is None:
        rollout = RolloutConfig.from_spec(compiled.task.learning)
    args = (str(task), str(policy), None if build_dir is None else str(build_dir), rollout,
            rollout_workers)
    jobs: list[tuple] = [(seed, i) if options is None else (seed, i, options[i])
                         for i in range(trials)]
    book = None if journal is None else _journal(journal, compiled, policy, trials, seed,
                                                 rollout, options)
    done: dict[int, EpisodeResult] = {} if book is None else book.load(say)
    if done:
        say(f"resuming: {len(done)} of {trials} trials kept from {book.path}")
    todo = [(i, j) for i, j in enumerate(jobs) if i not in done]
    n_workers = max(1, min(workers or os.cpu_count() or 1, len(todo) or 1))
    t0 = time.perf_counter()

    def finish(i: int, res: EpisodeResult) -> None:
        done[i] = res
        if book is not None:
            book.append(i, res)
        advance(res)

    if book is not None:
        book.start(done)
    try:
        with _progress(progress, trials, "evaluating") as advance:
            for i in sorted(done):
                advance(done[i])
            if todo and n_workers == 1:
                _init(*args)
                try:
                    for i, j in todo:
                        finish(i, _trial(j))
                finally:
                    _WORKER.pop("decider").close()
            elif todo:
                with ProcessPoolExecutor(n_workers, mp_context=get_context("spawn"),
                                         initializer=_init, initargs=(*args, os.getpid())
                                         ) as pool:
                    futures = {pool.submit(_trial, j): i for i, j in todo}
                    for f in as_completed(futures):
                        finish(futures[f], f.result())
    finally:
        if book is not None:
            book.close()
    extra: dict[str, Any] = {"rollout_config": rollout.to_json()}
    if len(todo) < trials:
        extra["resumed_trials"] = trials - len(todo)
    return Evaluation([done[i] for i in range(trials)], rollout.enabled, seed,
                      time.perf_counter() - t0, n_workers, str(policy), str(task), extra)


def _journal(path: str | Path, compiled, policy: str | Path, trials: int, seed: int,
             rollout: RolloutConfig, options: list[TrialOptions] | None):
    """The journal of this evaluation: what makes its trials these trials."""
    from dataclasses import asdict

    from .common.task_hash import task_hash
    from .journal import Journal, file_sha256

    return Journal(path, {
        "task_hash": task_hash(compiled), "policy_sha256": file_sha256(policy),
        "trials": trials, "seed": seed, "rollout_config": rollout.to_json(),
        "controller_revision": CONTROLLER_REVISION,
        "options": None if options is None else [asdict(o) for o in options]})


class _progress:
    """The progress bar with the running success rate (drawing nothing when disabled)."""

    def __init__(self, enabled: bool, total: int, what: str):
        self.bar, self.task = progress_bar(what, total, unit="trials", enabled=enabled)
        self.ok = self.n = 0

    def __enter__(self):
        self.bar.start()

        def advance(r: EpisodeResult) -> None:
            self.n += 1
            self.ok += r.success
            self.bar.update(self.task, advance=1, note=f"success {self.ok}/{self.n}")
        return advance

    def __exit__(self, *exc):
        self.bar.stop()
        return False
