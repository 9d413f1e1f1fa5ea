"""What one episode did, in the form the pictures of a run read (replay, timeline, mode path).

Per control step: t (s), q and the tracked mode index; optionally the smallest distance on the
true shapes (m, per step). Per decision: its time, the action taken and the Q-values of the
actions. Events: disturbances (drop, obstacle, push) with their time, and obstacles added at
run time (appear time and their task-file description).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..compiler import CompiledTask
    from ..env.actions import ActionSet
    from ..learn.episode import EpisodeResult


@dataclass
class DecisionEntry:
    t: float
    action: int
    q_values: np.ndarray


@dataclass
class Event:
    t: float
    kind: str
    text: str


@dataclass
class RunRecord:
    task: str
    mode_labels: list[str]
    action_labels: list[str]
    t: np.ndarray
    q: np.ndarray
    mode: np.ndarray
    success: bool
    time_s: float
    decisions: list[DecisionEntry] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    added_obstacles: list[tuple[float, dict[str, Any]]] = field(default_factory=list)
    min_distance: np.ndarray | None = None
    """Per step, aligned with ``t`` (m); inf where no pair is checked."""

    def action_at(self, t: float) -> int | None:
        """The action running at time t (the last decision at or before t)."""
        cur = None
        for d in self.decisions:
            if d.t <= t + 1e-9:
                cur = d.action
        return cur

    def mode_path(self) -> list[int]:
        """Tracked modes in order, consecutive repeats merged."""
        out: list[int] = []
        for m in self.mode.tolist():
            if not out or out[-1] != m:
                out.append(int(m))
        return out

    @classmethod
    def from_episode(cls, compiled: CompiledTask, actions: ActionSet, res: EpisodeResult
                     ) -> RunRecord:
        if res.trajectory is None:
            raise ValueError("the episode was run without record=True")
        tr = res.trajectory
        decisions = [DecisionEntry(float(t), int(a), np.asarray(q, dtype=float))
                     for t, a, q in res.decision_log]
        extra = res.extra or {}
        events = [Event(float(e["t"]), str(e["kind"]), str(e["text"]))
                  for e in extra.get("events", [])]
        added = [(float(o["t"]), dict(o["obstacle"])) for o in extra.get("added_obstacles", [])]
        md = extra.get("min_distance_series")
        if md is not None and len(md) == len(tr.t) - 1:  # no distance before the first step
            md = [md[0], *md] if md else md
        return cls(compiled.task.name, [m.label for m in compiled.graph.modes],
                   [actions.label(a) for a in range(len(actions))], tr.t, tr.q, tr.mode,
                   res.success, res.time_s, decisions, events, added,
                   None if md is None else np.asarray(md, dtype=float))
