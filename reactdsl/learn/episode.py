"""One episode of the learned switching policy in simulation, and what it did.

The episode starts from a given state (or a valid random start in the task's start mode),
takes a decision every 1 / ``decision_hz`` seconds (``policy.rollout.Decider``) and ends in the
goal set (success) or at the horizon (60 s by default: failure).

``back_and_forth`` counts the paper's failure mode, switching between two controllers and back:
decisions i ≥ 2 with a_i ≠ a_{i−1} and a_i = a_{i−2}.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..env.task_env import TaskEnv
from ..sim.state import State
from .policy.rollout import Decider
from .step_tap import Probe, StepTap


@dataclass
class Trajectory:
    """Every control step: t (s), q, q̇ (rad or m, per s) and the tracked mode index."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    mode: np.ndarray

    def save(self, path, **extra) -> None:
        from ..files import atomic_write

        atomic_write(path, lambda f: np.savez_compressed(
            f, t=self.t, q=self.q, qd=self.qd, mode=self.mode, **extra), binary=True)


@dataclass
class EpisodeResult:
    success: bool
    time_s: float
    """Simulated time at the end (s): the execution time when successful."""
    decisions: int
    actions: list[int]
    modes: list[str]
    """The tracked modes in order (consecutive repeats merged)."""
    back_and_forth: int
    braked: int
    clipped: int
    min_distance: float
    """Smallest collision distance the controllers saw (m)."""
    trajectory: Trajectory | None = field(default=None, repr=False)
    decision_log: list[tuple[float, int, np.ndarray]] = field(default_factory=list, repr=False)
    """With ``record``: (t, action, Q-values) of every decision."""
    extra: dict | None = None
    """What the probes reported (``step_tap``), by probe name, plus their events."""
    decide_s: list[float] = field(default_factory=list, repr=False)
    """Wall time of each decision (s; roll-outs included), measured on this machine; not in
    ``to_json``, so that a trial's record is the same on every run."""
    period_s: float = 1.0
    """The decision period 1 / ``decision_hz`` (s): a decision that takes longer is late."""

    def to_json(self) -> dict:
        out = {"success": self.success, "time_s": self.time_s, "decisions": self.decisions,
               "actions": self.actions, "modes": self.modes,
               "back_and_forth": self.back_and_forth, "braked": self.braked,
               "clipped": self.clipped, "min_distance": self.min_distance}
        if self.extra:
            out.update({k: v for k, v in self.extra.items() if k != "min_distance_series"})
        return out


def back_and_forth(actions: list[int]) -> int:
    return sum(1 for i in range(2, len(actions))
               if actions[i] != actions[i - 1] and actions[i] == actions[i - 2])


def run_episode(env: TaskEnv, decider: Decider, *, start: State | None = None,
                seed: int | None = None, record: bool = False,
                probes: Sequence[Probe] = ()) -> EpisodeResult:
    """``record``: keep the trajectory (from the start state on) and the decisions;
    ``probes`` run after every control step (disturbances, measurements)."""
    options = {"state": start} if start is not None else None
    obs, info = env.reset(seed=seed, options=options)
    decider.reset()
    env.recorder = StepTap(env, probes, record) if probes or record else None
    if record:
        s0 = env.state
        list.append(env.recorder, (s0.t, s0.q.copy(), s0.qd.copy(), s0.mode))
    for p in probes:
        p.start(env)
    log: list[tuple[float, int, np.ndarray]] = []
    modes = [info["mode_label"]]
    actions: list[int] = []
    decide_s: list[float] = []
    braked = clipped = 0
    min_d = np.inf
    done = info["is_success"]
    truncated = False
    while not done and not truncated:
        t0 = time.perf_counter()
        d = decider.decide(obs)
        decide_s.append(time.perf_counter() - t0)
        a = d.action
        actions.append(a)
        if record:
            log.append((float(env.state.t), a, np.asarray(d.q_values, dtype=float).copy()))
        obs, _, done, truncated, info = env.step(a)
        braked += info["braked"]
        clipped += info["clipped"]
        min_d = min(min_d, info["min_distance"])
        if info["mode_label"] != modes[-1]:
            modes.append(info["mode_label"])
    traj = None
    if record:
        rec = env.recorder or []
        traj = Trajectory(np.array([r[0] for r in rec]), np.array([r[1] for r in rec]),
                          np.array([r[2] for r in rec]), np.array([r[3] for r in rec]))
    env.recorder = None
    extra = probe_reports(probes) if probes else None
    return EpisodeResult(bool(done), float(env.state.t), len(actions), actions, modes,
                         back_and_forth(actions), braked, clipped, float(min_d), traj, log,
                         extra, decide_s, 1.0 / env.compiled.task.learning.decision_hz)


def probe_reports(probes: Sequence[Probe]) -> dict:
    """Each probe's report under its name; events and added obstacles gathered in time
    order."""
    out: dict = {}
    events: list[dict] = []
    added: list[dict] = []
    for p in probes:
        rep = dict(p.report())
        events += rep.pop("events", [])
        added += rep.pop("added_obstacles", [])
        if "min_distance_series" in rep:
            out["min_distance_series"] = rep.pop("min_distance_series")
        out[p.name] = rep
    out["events"] = sorted(events, key=lambda e: e["t"])
    out["added_obstacles"] = added
    return out
